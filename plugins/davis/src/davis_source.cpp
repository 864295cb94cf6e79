#include "efio/plugins/davis/davis_source.hpp"

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <fstream>
#include <mutex>
#include <span>
#include <thread>

#include <libusb-1.0/libusb.h>

#include "efio/core/error.hpp"

namespace efio::davis {

namespace {

const char* kNoCamera = "no DAVIS camera found (vendor 0x152A, products 0x841A/0x841B)";
const char* kUdevHint =
    "install efio's udev rule and replug the camera: sudo cp plugins/davis/udev/65-efio-davis.rules "
    "/etc/udev/rules.d/ && sudo udevadm control --reload-rules";

// bmRequestType of the vendor configuration requests (libusb's enums do not mix in C++20).
constexpr std::uint8_t kVendorOut = 0x40, kVendorIn = 0xC0;

std::string usbError(int code) { return libusb_error_name(code); }

struct Context {
  libusb_context* ctx = nullptr;
  Context() {
    if (int r = libusb_init(&ctx); r != 0) throw DeviceError("cannot initialise libusb: " + usbError(r));
  }
  ~Context() {
    if (ctx) libusb_exit(ctx);
  }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
};

bool isDavis(const libusb_device_descriptor& d) {
  return d.idVendor == kVendorId && (d.idProduct == kProductFx2 || d.idProduct == kProductFx3);
}

std::string serialOf(libusb_device_handle* h, const libusb_device_descriptor& d) {
  unsigned char buf[64] = {};
  if (d.iSerialNumber == 0) return {};
  const int n = libusb_get_string_descriptor_ascii(h, d.iSerialNumber, buf, sizeof buf - 1);
  return n > 0 ? std::string(reinterpret_cast<char*>(buf), static_cast<std::size_t>(n)) : std::string();
}

// Calls f(device, descriptor, handle or nullptr, open error) for every DAVIS on the bus.
template <class F>
void forEachDavis(libusb_context* ctx, F&& f) {
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(ctx, &list);
  if (n < 0) throw DeviceError("cannot list USB devices: " + usbError(static_cast<int>(n)));
  struct Free {
    libusb_device** l;
    ~Free() { libusb_free_device_list(l, 1); }
  } free_list{list};
  for (ssize_t i = 0; i < n; ++i) {
    libusb_device_descriptor d{};
    if (libusb_get_device_descriptor(list[i], &d) != 0 || !isDavis(d)) continue;
    libusb_device_handle* h = nullptr;
    const int r = libusb_open(list[i], &h);
    if (f(list[i], d, r == 0 ? h : nullptr, r)) return;  // f takes ownership of h when it returns true
    if (h) libusb_close(h);
  }
}

DeviceDescription describe(libusb_device* dev, const libusb_device_descriptor& d, libusb_device_handle* h, int open_result) {
  DeviceDescription x;
  x.bus = libusb_get_bus_number(dev);
  x.address = libusb_get_device_address(dev);
  x.product = d.idProduct;
  x.firmware = d.bcdDevice & 0xFF;
  if (h) x.serial = serialOf(h, d);
  else x.open_error = usbError(open_result);
  return x;
}

}  // namespace

std::vector<DeviceDescription> listDavisDevices() {
  Context c;
  std::vector<DeviceDescription> out;
  forEachDavis(c.ctx, [&](libusb_device* dev, const libusb_device_descriptor& d, libusb_device_handle* h, int r) {
    out.push_back(describe(dev, d, h, r));
    return false;
  });
  return out;
}

struct DavisSource::Impl {
  DavisOptions options;
  Context usb;
  libusb_device_handle* handle = nullptr;
  bool claimed = false;
  std::string where;  // "DAVIS346 serial 00000123 (bus 1 device 4)"
  Chip chip = Chip::Davis240;
  double adc_clock_mhz = 30;
  DecoderOptions decoder_options;
  std::unique_ptr<DavisDecoder> decoder;
  AutoExposure auto_exposure;
  double exposure_us = 0;
  std::ofstream raw_out;
  std::vector<Trigger> triggers;
  Batch pending;

  // Shared with the USB thread.
  std::mutex mutex;
  std::condition_variable cv;
  std::deque<std::vector<std::uint8_t>> queue;
  std::string failure;  // set once: the stream is over
  UsbCounts counts;
  int active = 0;
  std::atomic<bool> stopping{false};
  std::vector<libusb_transfer*> transfers;
  std::vector<std::vector<std::uint8_t>> buffers;
  std::thread thread;

  explicit Impl(const DavisOptions& o) : options(o), auto_exposure(o.auto_exposure), exposure_us(o.device.exposure_us) {}

  ~Impl() {
    if (handle) {
      if (!transfers.empty()) {
        // Stop the camera first (errors ignored: it may be unplugged), then the transfers.
        for (const Step& s : stopSequence()) write(s, false);
        stopping = true;
        {
          std::lock_guard lock(mutex);
          for (auto* t : transfers) libusb_cancel_transfer(t);
        }
        if (thread.joinable()) thread.join();
        for (int i = 0; i < 50 && active > 0; ++i) {  // no USB thread (start failed): reap here
          timeval tv{0, 20'000};
          libusb_handle_events_timeout_completed(usb.ctx, &tv, nullptr);
        }
        for (auto* t : transfers) libusb_free_transfer(t);
      }
      if (claimed) libusb_release_interface(handle, 0);
      libusb_close(handle);
    }
  }

  [[noreturn]] void fail(const std::string& what) const { throw DeviceError(where + ": " + what); }

  bool write(const Step& s, bool check = true) {
    if (s.kind == Step::Wait) {
      std::this_thread::sleep_for(std::chrono::milliseconds(s.value));
      return true;
    }
    unsigned char v[4] = {std::uint8_t(s.value >> 24), std::uint8_t(s.value >> 16), std::uint8_t(s.value >> 8), std::uint8_t(s.value)};
    const int r = libusb_control_transfer(handle, kVendorOut,
                                          kRequestConfig, s.module, s.param, v, 4, 1000);
    if (r != 4 && check)
      fail("configuration write (module " + std::to_string(s.module) + ", parameter " + std::to_string(s.param) +
           ") failed: " + usbError(r < 0 ? r : LIBUSB_ERROR_IO));
    return r == 4;
  }
  std::uint32_t read(std::uint8_t module, std::uint8_t param) {
    unsigned char v[4] = {};
    const int r = libusb_control_transfer(handle, kVendorIn,
                                          kRequestConfig, module, param, v, 4, 1000);
    if (r != 4)
      fail("configuration read (module " + std::to_string(module) + ", parameter " + std::to_string(param) +
           ") failed: " + usbError(r < 0 ? r : LIBUSB_ERROR_IO));
    return (std::uint32_t{v[0]} << 24) | (std::uint32_t{v[1]} << 16) | (std::uint32_t{v[2]} << 8) | v[3];
  }

  void open() {
    std::vector<DeviceDescription> seen;
    forEachDavis(usb.ctx, [&](libusb_device* dev, const libusb_device_descriptor& d, libusb_device_handle* h, int r) {
      DeviceDescription x = describe(dev, d, h, r);
      seen.push_back(x);
      if (!h || (!options.serial.empty() && x.serial != options.serial)) return false;
      const int need = d.idProduct == kProductFx2 ? kRequiredFirmwareFx2 : kRequiredFirmwareFx3;
      where = std::string(d.idProduct == kProductFx2 ? "DAVIS (FX2)" : "DAVIS (FX3)") + " serial " + x.serial + " (bus " +
              std::to_string(x.bus) + " device " + std::to_string(x.address) + ")";
      if (x.firmware < need) {
        libusb_close(h);
        throw DeviceError(where + ": firmware version " + std::to_string(x.firmware) + ", efio needs at least " +
                          std::to_string(need) + " (update it with iniVation's flashy)");
      }
      handle = h;
      return true;
    });
    if (handle) return;
    if (seen.empty()) throw DeviceError(kNoCamera);
    std::string list;
    for (const auto& x : seen)
      list += (list.empty() ? "" : ", ") + ("bus " + std::to_string(x.bus) + " device " + std::to_string(x.address)) +
              (x.serial.empty() ? " (" + x.open_error + ")" : " serial " + x.serial);
    for (const auto& x : seen)
      if (x.open_error == usbError(LIBUSB_ERROR_ACCESS))
        throw DeviceError("DAVIS camera at bus " + std::to_string(x.bus) + " device " + std::to_string(x.address) +
                          ": permission denied; " + kUdevHint);
    if (!options.serial.empty()) throw DeviceError("no DAVIS camera with serial '" + options.serial + "' (found: " + list + ")");
    throw DeviceError("no DAVIS camera could be opened (found: " + list + ")");
  }

  void configure() {
    int config = 0;
    if (libusb_get_configuration(handle, &config) != 0 || config != 1)
      if (int r = libusb_set_configuration(handle, 1); r != 0) fail("cannot set USB configuration 1: " + usbError(r));
    if (int r = libusb_claim_interface(handle, 0); r != 0)
      fail(r == LIBUSB_ERROR_BUSY ? std::string("in use by another program (interface 0 is claimed)")
                                  : "cannot claim interface 0: " + usbError(r));
    claimed = true;
    const std::uint32_t logic = read(module::sysinfo, param::sysinfo_logic_version);
    const std::uint32_t patch = read(module::sysinfo, param::sysinfo_logic_patch);
    if (logic != kRequiredLogicVersion || patch < kRequiredLogicPatch)
      fail("logic version " + std::to_string(logic) + "." + std::to_string(patch) + ", efio needs " +
           std::to_string(kRequiredLogicVersion) + "." + std::to_string(kRequiredLogicPatch) +
           " or a later patch (update it with iniVation's flashy)");
    chip = chipFromId(read(module::sysinfo, param::sysinfo_chip_id));
    where = std::string(chipInfo(chip).name) + where.substr(where.find(' '));
    // The ADC clock as it really runs: nominal MHz × deviation / 1000.
    adc_clock_mhz = read(module::sysinfo, param::sysinfo_adc_clock) * (read(module::sysinfo, param::sysinfo_clock_deviation) / 1000.0);
    if (!(adc_clock_mhz > 0)) fail("reports an ADC clock of 0 MHz");
    const std::uint32_t dvs_orientation = read(module::dvs, param::dvs_orientation);
    const std::uint32_t aps_orientation = read(module::aps, param::aps_orientation);
    const std::uint32_t imu_orientation = read(module::imu, param::imu_orientation);
    decoder_options.chip = chip;
    decoder_options.dvs_swap_xy = dvs_orientation & 4u;
    decoder_options.aps_swap_xy = aps_orientation & 4u;
    decoder_options.aps_flip_x = aps_orientation & 2u;
    decoder_options.aps_flip_y = aps_orientation & 1u;
    decoder_options.imu_flip_x = imu_orientation & 4u;
    decoder_options.imu_flip_y = imu_orientation & 2u;
    decoder_options.imu_flip_z = imu_orientation & 1u;
    decoder_options.imu_axes = options.imu_axes;
    decoder_options.adc_clock_mhz = adc_clock_mhz;
    for (const Step& s : defaultConfiguration(chip, options.device, adc_clock_mhz)) write(s);
  }

  static void LIBUSB_CALL onTransfer(libusb_transfer* t) {
    auto* self = static_cast<Impl*>(t->user_data);
    std::unique_lock lock(self->mutex);
    if (t->status == LIBUSB_TRANSFER_COMPLETED) {
      ++self->counts.transfers;
      if (t->actual_length > 0) {
        if (self->queue.size() >= self->options.queue_transfers) ++self->counts.dropped_transfers;
        else self->queue.emplace_back(t->buffer, t->buffer + t->actual_length);
      }
      if (!self->stopping && libusb_submit_transfer(t) == 0) {
        self->cv.notify_all();
        return;
      }
    } else if (t->status != LIBUSB_TRANSFER_CANCELLED && self->failure.empty()) {
      self->failure = t->status == LIBUSB_TRANSFER_NO_DEVICE ? std::string("camera disconnected")
                      : t->status == LIBUSB_TRANSFER_STALL   ? std::string("bulk endpoint stalled")
                                                             : "USB transfer failed (status " + std::to_string(t->status) + ")";
    }
    --self->active;
    self->cv.notify_all();
  }

  void start() {
    for (const Step& s : haltSequence()) write(s);
    libusb_clear_halt(handle, kDataEndpoint);
    buffers.assign(static_cast<std::size_t>(options.transfers), std::vector<std::uint8_t>(options.transfer_bytes));
    for (auto& b : buffers) {
      libusb_transfer* t = libusb_alloc_transfer(0);
      if (!t) fail("cannot allocate a USB transfer");
      libusb_fill_bulk_transfer(t, handle, kDataEndpoint, b.data(), static_cast<int>(b.size()), &Impl::onTransfer, this, 0);
      transfers.push_back(t);
      std::lock_guard lock(mutex);
      if (int r = libusb_submit_transfer(t); r != 0) fail("cannot submit a bulk transfer: " + usbError(r));
      ++active;
    }
    thread = std::thread([this] {
      timeval tv{0, 100'000};
      for (;;) {
        {
          std::lock_guard lock(mutex);
          if (active == 0 && (stopping || !failure.empty())) return;
        }
        libusb_handle_events_timeout_completed(usb.ctx, &tv, nullptr);
      }
    });
    // efio time: the host's clock when the device clock starts (the decoder adds device µs).
    for (const Step& s : startSequence(options.device)) {
      if (s.kind == Step::Write && s.module == module::mux && s.param == param::mux_timestamp_run && s.value == 1)
        decoder_options.time_offset = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                          std::chrono::system_clock::now().time_since_epoch()).count();
      write(s);
    }
    decoder = std::make_unique<DavisDecoder>(decoder_options);
  }

  void adjustExposure(std::span<const Frame> frames) {
    for (const Frame& f : frames) {
      const auto next = auto_exposure.update(f.image, exposure_us);
      if (!next) continue;
      exposure_us = *next;
      write(Step::write(module::aps, param::aps_exposure, microsecondsToCycles(exposure_us, adc_clock_mhz)));
      std::lock_guard lock(mutex);
      ++counts.exposure_changes;
    }
  }

  std::optional<Batch> next() {
    const auto deadline_step = std::chrono::nanoseconds(options.data_timeout);
    auto last_data = std::chrono::steady_clock::now();
    for (;;) {
      std::vector<std::vector<std::uint8_t>> got;
      std::string failed;
      {
        std::unique_lock lock(mutex);
        cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return !queue.empty() || !failure.empty(); });
        got.assign(std::make_move_iterator(queue.begin()), std::make_move_iterator(queue.end()));
        queue.clear();
        failed = failure;
      }
      for (const auto& bytes : got) {
        if (raw_out.is_open()) raw_out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
        const std::size_t frames_before = pending.frames.size();
        decoder->feed(bytes, pending, &triggers);
        adjustExposure(std::span<const Frame>(pending.frames).subspan(frames_before));
      }
      const auto now = std::chrono::steady_clock::now();
      if (!got.empty()) last_data = now;
      const bool stop = options.stop && options.stop->load();
      const auto span = timeSpan(pending);
      const bool full = span && span->length() >= options.batch_duration;
      if (full || ((stop || !failed.empty()) && !pending.empty())) {
        Batch out = std::move(pending);
        pending = Batch{};
        return out;
      }
      if (stop) return std::nullopt;
      if (!failed.empty()) fail(failed);
      if (now - last_data > deadline_step)
        fail("no data for " + std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(deadline_step).count()) + " ms");
    }
  }
};

DavisSource::DavisSource(const DavisOptions& options) : impl_(std::make_unique<Impl>(options)) {
  if (options.transfers < 1 || options.transfer_bytes < 512 || options.queue_transfers < 1)
    throw ConfigError("DAVIS source: at least 1 transfer of 512 bytes and a queue of 1");
  impl_->open();
  impl_->configure();
  if (!options.raw_out.empty()) {
    impl_->raw_out.open(options.raw_out, std::ios::binary);
    if (!impl_->raw_out) throw FileError(options.raw_out.string(), "cannot write file");
  }
  impl_->start();
  info_.name = impl_->where;
  info_.width = impl_->decoder->width();
  info_.height = impl_->decoder->height();
  info_.has_events = options.device.dvs;
  info_.has_frames = options.device.aps;
  info_.has_imu = options.device.imu;
}

DavisSource::~DavisSource() = default;
std::optional<Batch> DavisSource::next() { return impl_->next(); }
const DecoderCounts& DavisSource::counts() const { return impl_->decoder->counts(); }
UsbCounts DavisSource::usbCounts() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->counts;
}
ChipInfo DavisSource::chip() const { return chipInfo(impl_->chip); }
const std::vector<Trigger>& DavisSource::triggers() const { return impl_->triggers; }

}  // namespace efio::davis
