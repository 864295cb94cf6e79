// efio_record: records a live DAVIS camera, or decodes a raw capture, to an ECD folder.
//   efio_record --davis [--serial S] [--duration SEC] [--raw-out FILE] [--calib FILE] --out DIR
//   efio_record --raw-in FILE --chip davis240c|davis346 [--calib FILE] --out DIR
//   efio_record --list
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include "common/options.hpp"
#include "common/progress.hpp"
#include "efio/core/error.hpp"
#include "efio/plugins/davis/davis_source.hpp"
#include "efio/plugins/davis/raw_capture_source.hpp"
#include "efio/plugins/ecd/ecd_writer.hpp"

namespace fs = std::filesystem;
using namespace efio;

namespace {

const char* kUsage = R"(usage:
  efio_record --davis [options] --out DIR     record the camera (Ctrl-C stops)
  efio_record --raw-in FILE --chip CHIP --out DIR
                                              decode a raw capture (CHIP: davis240c or davis346)
  efio_record --list                          list the DAVIS cameras plugged in
options (--davis):
  --serial S          the camera's serial number (when several are plugged in)
  --duration SEC      stop after SEC seconds of data (default: until Ctrl-C)
  --raw-out FILE      also write the raw USB byte stream (readable with --raw-in)
  --exposure US       initial APS exposure in µs (default 4000)
  --frame-interval US APS frame period in µs (default 40000)
  --no-auto-exposure  keep the exposure fixed
  --ae-target V       mean intensity auto-exposure aims at (default 70)
options (both):
  --calib FILE        copy this calibration file into DIR
)";

std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop = true; }

struct Totals {
  std::size_t events = 0, imu = 0, frames = 0;
  std::optional<Timestamp> first;
  Timestamp last = 0;
  void add(const Batch& b) {
    events += b.events.size(), imu += b.imu.size(), frames += b.frames.size();
    if (const auto s = timeSpan(b)) {
      first = first ? std::min(*first, s->first) : s->first;
      last = std::max(last, s->last);
    }
  }
  double seconds() const { return first ? nsToSeconds(last - *first) : 0.0; }
  std::string text() const {
    char s[160];
    std::snprintf(s, sizeof s, "%zu events, %zu frames, %zu IMU samples over %.3f s", events, frames, imu, seconds());
    return s;
  }
};

void printDrops(const davis::DecoderCounts& c) {
  if (c.dropped() == 0 && c.row_only_glitches == 0) return;
  std::fprintf(stderr,
               "efio_record: decoder dropped %llu words or samples: %llu bad addresses, %llu incomplete IMU samples, "
               "%llu invalid frames, %llu stray words, %llu unknown words, %llu back in time, %llu out of range; "
               "%llu row-only glitches\n",
               static_cast<unsigned long long>(c.dropped()), static_cast<unsigned long long>(c.bad_addresses),
               static_cast<unsigned long long>(c.incomplete_imu), static_cast<unsigned long long>(c.invalid_frames),
               static_cast<unsigned long long>(c.stray_words), static_cast<unsigned long long>(c.unknown_words),
               static_cast<unsigned long long>(c.time_went_back), static_cast<unsigned long long>(c.time_out_of_range),
               static_cast<unsigned long long>(c.row_only_glitches));
}

}  // namespace

int main(int argc, char** argv) {
  try {
    bool live = false, list = false;
    std::string raw_in, chip, out, calib;
    double duration = 0;
    davis::DavisOptions o;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw ConfigError(a + " needs a value");
        return argv[++i];
      };
      if (a == "--davis") live = true;
      else if (a == "--list") list = true;
      else if (a == "--raw-in") raw_in = value();
      else if (a == "--chip") chip = value();
      else if (a == "--out") out = value();
      else if (a == "--calib") calib = value();
      else if (a == "--serial") o.serial = value();
      else if (a == "--duration") duration = examples::number<double>(a, value());
      else if (a == "--raw-out") o.raw_out = value();
      else if (a == "--exposure") o.device.exposure_us = examples::number<double>(a, value());
      else if (a == "--frame-interval") o.device.frame_interval_us = examples::number<double>(a, value());
      else if (a == "--no-auto-exposure") o.auto_exposure.enabled = false;
      else if (a == "--ae-target") o.auto_exposure.target = examples::number<double>(a, value());
      else if (a == "--help" || a == "-h") {
        std::cout << kUsage;
        return 0;
      } else {
        throw ConfigError("unknown option '" + a + "' (see --help)");
      }
    }
    if (list) {
      const auto devices = davis::listDavisDevices();
      if (devices.empty()) std::cout << "no DAVIS camera found (vendor 0x152A, products 0x841A/0x841B)\n";
      for (const auto& d : devices)
        std::printf("bus %d device %d: %s, firmware %d, serial %s\n", d.bus, d.address,
                    d.product == davis::kProductFx2 ? "FX2 (DAVIS240)" : "FX3 (DAVIS346)", d.firmware,
                    d.serial.empty() ? ("unreadable: " + d.open_error).c_str() : d.serial.c_str());
      return 0;
    }
    if (live == !raw_in.empty()) throw ConfigError("give either --davis or --raw-in FILE (see --help)");
    if (out.empty()) throw ConfigError("--out DIR is required");
    if (!raw_in.empty() && chip.empty()) throw ConfigError("--raw-in needs --chip davis240c or davis346");
    if (!calib.empty() && !fs::exists(calib)) throw FileError(calib, "no such file or directory");

    std::unique_ptr<Source> source;
    if (live) {
      std::signal(SIGINT, onSignal);
      std::signal(SIGTERM, onSignal);
      o.stop = &g_stop;
      source = std::make_unique<davis::DavisSource>(o);
      std::fprintf(stderr, "efio_record: recording %s%s; Ctrl-C stops\n", source->info().name.c_str(),
                   o.raw_out.empty() ? "" : (" (raw stream to " + o.raw_out.string() + ")").c_str());
    } else {
      davis::RawCaptureOptions ro;
      ro.decoder.chip = davis::chipFromName(chip);
      source = std::make_unique<davis::RawCaptureSource>(raw_in, ro);
    }
    ecd::EcdWriter writer(out);
    Totals totals;
    examples::Progress progress("recording", duration > 0 ? duration : 0);
    while (auto b = source->next()) {
      writer.write(*b);
      totals.add(*b);
      if (live) progress.update(totals.seconds(), totals.text());
      if (duration > 0 && totals.seconds() >= duration) break;
    }
    writer.close();
    if (live) progress.finish(totals.text());
    if (!calib.empty()) fs::copy_file(calib, fs::path(out) / fs::path(calib).filename(), fs::copy_options::overwrite_existing);
    if (auto* d = dynamic_cast<davis::DavisSource*>(source.get())) {
      printDrops(d->counts());
      const auto u = d->usbCounts();
      if (u.dropped_transfers) std::fprintf(stderr, "efio_record: %llu USB transfers dropped (queue full)\n", static_cast<unsigned long long>(u.dropped_transfers));
    } else if (auto* r = dynamic_cast<davis::RawCaptureSource*>(source.get())) {
      printDrops(r->counts());
    }
    std::printf("efio_record: wrote %s: %s\n", out.c_str(), totals.text().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "efio_record: " << e.what() << '\n';
    return 1;
  }
}
