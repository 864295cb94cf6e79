// The DAVIS plugin without a camera: the decoder against streams built word by word from
// the protocol, the protocol tables, raw captures, and discovery.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <random>

#include "efio/core/error.hpp"
#include "efio/core/memory_source.hpp"
#include "efio/imu/noise.hpp"
#include "efio/plugins/davis/davis_source.hpp"
#include "efio/plugins/davis/decoder.hpp"
#include "efio/plugins/davis/raw_capture_source.hpp"
#include "../test_helpers.hpp"
#include "davis_stream.hpp"

using namespace efio;
using efio::test::DavisStream;

namespace {

constexpr double kPi = 3.14159265358979323846;

Batch decode(const std::vector<std::uint8_t>& bytes, const davis::DecoderOptions& o = {}, davis::DecoderCounts* counts = nullptr,
             std::vector<davis::Trigger>* triggers = nullptr) {
  davis::DavisDecoder d(o);
  Batch b;
  d.feed(bytes, b, triggers);
  if (counts) *counts = d.counts();
  return b;
}

davis::DecoderOptions chip346() {
  davis::DecoderOptions o;
  o.chip = davis::Chip::Davis346;
  return o;
}

// A stream of every kind: events, an IMU sample, a small-chip frame, a trigger, wraps.
DavisStream mixedStream() {
  DavisStream s;
  s.reset();
  s.event(10, 1, 2, true);
  s.event(20, 3, 2, false);
  s.column(4, true);  // another column on the same row, same time
  s.imu(1000, {100, -200, 8192}, 0, {10, 20, -30});
  s.event(70000, 239, 179, true);  // after two wraps
  s.time(70001);
  s.special(3);  // external input, rising edge
  return s;
}

}  // namespace

TEST_CASE("DAVIS decoder: polarity events with their rows, columns, polarity and time", "[davis]") {
  DavisStream s;
  s.event(10, 1, 2, true);
  s.event(20, 3, 2, false);
  s.column(4, true);
  davis::DecoderCounts c;
  const Batch b = decode(s.bytes, {}, &c);
  REQUIRE(b.events.size() == 3);
  CHECK(b.events[0] == Event{10'000, 1, 2, true});
  CHECK(b.events[1] == Event{20'000, 3, 2, false});
  CHECK(b.events[2] == Event{20'000, 4, 2, true});
  CHECK(c.events == 3);
  CHECK(c.dropped() == 0);
}

TEST_CASE("DAVIS decoder: the same output for chunks split at every byte offset", "[davis]") {
  const DavisStream s = mixedStream();
  std::vector<davis::Trigger> whole_triggers;
  const Batch whole = decode(s.bytes, {}, nullptr, &whole_triggers);
  REQUIRE(whole.events.size() == 4);
  REQUIRE(whole.imu.size() == 1);
  REQUIRE(whole_triggers.size() == 1);
  for (std::size_t k = 0; k <= s.bytes.size(); ++k) {
    davis::DavisDecoder d;
    Batch b;
    std::vector<davis::Trigger> triggers;
    d.feed(std::span(s.bytes.data(), k), b, &triggers);
    d.feed(std::span(s.bytes.data() + k, s.bytes.size() - k), b, &triggers);
    INFO("split at byte " << k);
    CHECK(b.events == whole.events);
    CHECK(b.imu == whole.imu);
    CHECK(triggers == whole_triggers);
  }
  davis::DavisDecoder d;  // and one byte at a time
  Batch b;
  for (std::uint8_t byte : s.bytes) d.feed(std::span(&byte, 1), b);
  CHECK(b.events == whole.events);
  CHECK(b.imu == whole.imu);
}

TEST_CASE("DAVIS decoder: timestamp wraps, the overflow past 2^31 µs, and resets", "[davis]") {
  DavisStream s;
  const std::uint64_t t1 = 40'000, t2 = (1ull << 31) + 5, t3 = (1ull << 32) + 3 * 0x8000 + 7;
  s.event(t1, 0, 0, true);
  s.event(t2, 1, 0, true);
  s.event(t3, 2, 0, true);
  s.reset();  // the device clock restarts at 0; efio time goes on from t3
  s.event(100, 3, 0, true);
  davis::DecoderCounts c;
  const Batch b = decode(s.bytes, {}, &c);
  REQUIRE(b.events.size() == 4);
  CHECK(b.events[0].t == Timestamp(t1) * 1000);
  CHECK(b.events[1].t == Timestamp(t2) * 1000);
  CHECK(b.events[2].t == Timestamp(t3) * 1000);
  CHECK(b.events[3].t == Timestamp(t3 + 100) * 1000);
  CHECK(c.timestamp_resets == 1);
  CHECK(c.timestamp_wraps > 0);
  CHECK(c.dropped() == 0);

  davis::DecoderOptions o;
  o.time_offset = 1'700'000'000'000'000'000;  // a host clock epoch, as the live source sets
  CHECK(decode(s.bytes, o).events[0].t == o.time_offset + Timestamp(t1) * 1000);
}

TEST_CASE("DAVIS decoder: IMU samples at every full-scale code, in m/s² and rad/s, with the ROS driver's axes",
          "[davis]") {
  for (int code = 0; code < 4; ++code) {
    DavisStream s;
    // 8192 LSB is half a g at ±2 g (code 0) and doubles with each code; 16384 LSB is 125 °/s at ±250 °/s.
    s.imu(500, {8192, -8192, 16384}, 1234, {16384, -16384, 8192}, code, code);
    davis::DecoderCounts c;
    const Batch b = decode(s.bytes, {}, &c);
    REQUIRE(b.imu.size() == 1);
    const double g = 0.5 * (1 << code) * imu::kGravity, w = 125.0 * (1 << code) * kPi / 180.0;
    INFO("full-scale code " << code);
    CHECK(b.imu[0].t == 500'000);
    // Default axis map (−x, +y, −z).
    CHECK(b.imu[0].acc.x() == Approx(-g).epsilon(1e-12));
    CHECK(b.imu[0].acc.y() == Approx(-g).epsilon(1e-12));
    CHECK(b.imu[0].acc.z() == Approx(-2 * g).epsilon(1e-12));
    CHECK(b.imu[0].gyro.x() == Approx(-w).epsilon(1e-12));
    CHECK(b.imu[0].gyro.y() == Approx(-w).epsilon(1e-12));
    CHECK(b.imu[0].gyro.z() == Approx(-w / 2).epsilon(1e-12));
    CHECK(c.imu_samples == 1);
  }
}

TEST_CASE("DAVIS decoder: IMU flips and axis maps; an incomplete sample is dropped and counted", "[davis]") {
  DavisStream s;
  s.imu(500, {8192, 0, 0}, 0, {0, 0, 16384}, 0, 0);
  davis::DecoderOptions o;
  o.imu_axes = {{1, 0, 2}, {1, 1, 1}};  // body x = MPU y, body y = MPU x
  o.imu_flip_x = true;
  const Batch b = decode(s.bytes, o);
  REQUIRE(b.imu.size() == 1);
  CHECK(b.imu[0].acc.x() == 0.0);
  CHECK(b.imu[0].acc.y() == Approx(-0.5 * imu::kGravity));  // flipped MPU x
  CHECK(b.imu[0].gyro.z() == Approx(125.0 * kPi / 180.0));

  DavisStream short_sample;
  short_sample.imu(500, {1, 2, 3}, 0, {4, 5, 6}, 1, 1, 13);
  davis::DecoderCounts c;
  CHECK(decode(short_sample.bytes, {}, &c).imu.empty());
  CHECK(c.incomplete_imu == 1);
}

TEST_CASE("DAVIS decoder: an APS frame is reset − signal, saturated pixels white, timed at mid-exposure", "[davis]") {
  const int W = 346, H = 260;
  auto reset = [](int x, int y) { return x == 10 ? 300 : 600 + (x + y) % 100; };  // column 10: reset below 384
  auto signal = [&](int x, int y) {
    if (y == 20) return 0;              // no signal left: saturated
    if (x == 30) return reset(x, y) + 5;  // negative difference: black
    return reset(x, y) - (x * 7 + y * 3) % 400;
  };
  DavisStream s;
  s.frame(1000, 1200, 6200, W, H, reset, signal);
  davis::DecoderCounts c;
  const Batch b = decode(s.bytes, chip346(), &c);
  REQUIRE(b.frames.size() == 1);
  const Frame& f = b.frames[0];
  CHECK(f.t == 3'700'000);  // (1200 + 6200) / 2 µs
  REQUIRE(f.exposure);
  CHECK(*f.exposure == 5'000'000);
  REQUIRE(f.image.cols == W);
  REQUIRE(f.image.rows == H);
  int wrong = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int r = reset(x, y), sg = signal(x, y);
      const int v10 = (r < 384 || sg == 0) ? 1023 : std::clamp(r - sg, 0, 1023);
      wrong += f.image.at<std::uint8_t>(y, x) != ((v10 << 6) >> 8);
    }
  CHECK(wrong == 0);
  CHECK(f.image.at<std::uint8_t>(50, 10) == 255);
  CHECK(f.image.at<std::uint8_t>(20, 50) == 255);
  CHECK(f.image.at<std::uint8_t>(50, 30) == 0);
  CHECK(c.frames == 1);
  CHECK(c.dropped() == 0);
}

TEST_CASE("DAVIS decoder: the DAVIS240's ADC samples are read shifted by one", "[davis]") {
  DavisStream s;
  s.frame(0, 100, 200, 240, 180, [](int, int) { return 400; }, [](int, int) { return 300; });
  const Batch b = decode(s.bytes);
  REQUIRE(b.frames.size() == 1);
  CHECK(b.frames[0].image.at<std::uint8_t>(0, 0) == 50);  // (800 − 600) / 4
}

TEST_CASE("DAVIS decoder: a frame with a missing column is dropped and counted", "[davis]") {
  DavisStream s;
  s.frame(0, 100, 200, 346, 260, [](int, int) { return 600; }, [](int, int) { return 500; }, 345);
  s.frame(50'000, 50'100, 50'200, 346, 260, [](int, int) { return 600; }, [](int, int) { return 500; });
  davis::DecoderCounts c;
  const Batch b = decode(s.bytes, chip346(), &c);
  CHECK(b.frames.size() == 1);  // the next frame decodes again
  CHECK(c.invalid_frames == 1);
}

TEST_CASE("DAVIS decoder: orientation flips and swaps", "[davis]") {
  DavisStream s;
  s.frame(0, 100, 200, 346, 260, [](int, int) { return 600; }, [](int x, int y) { return x == 0 && y == 0 ? 500 : 600; });
  s.event(300, 5, 7, true);
  auto o = chip346();
  o.aps_flip_x = true;
  o.aps_flip_y = true;
  o.dvs_swap_xy = true;
  davis::DavisDecoder d(o);
  Batch b;
  d.feed(s.bytes, b);
  REQUIRE(b.frames.size() == 1);
  CHECK(b.frames[0].image.at<std::uint8_t>(259, 345) == 25);  // the lit pixel (100 → 25) at the far corner
  CHECK(b.frames[0].image.at<std::uint8_t>(0, 0) == 0);
  REQUIRE(b.events.size() == 1);
  CHECK(b.events[0] == Event{300'000, 7, 5, true});
  CHECK(d.width() == 260);
  CHECK(d.height() == 346);

  auto swapped = chip346();
  swapped.aps_swap_xy = true;
  const Batch t = decode(s.bytes, swapped);
  REQUIRE(t.frames.size() == 1);
  CHECK(t.frames[0].image.cols == 260);
  CHECK(t.frames[0].image.rows == 346);
}

TEST_CASE("DAVIS decoder: external triggers, the row-only glitch and bad addresses", "[davis]") {
  DavisStream s;
  s.time(42);
  s.special(2);
  s.special(4);
  s.special(17);
  s.row(5);
  s.row(6);  // the row 5 had no column: the DAVIS240 glitch
  s.column(9, true);
  s.row(200);  // beyond the 180 rows
  s.column(1, true);
  std::vector<davis::Trigger> triggers;
  davis::DecoderCounts c;
  const Batch b = decode(s.bytes, {}, &c, &triggers);
  REQUIRE(triggers.size() == 3);
  CHECK(triggers[0] == davis::Trigger{42'000, davis::TriggerKind::InputFalling});
  CHECK(triggers[1].kind == davis::TriggerKind::InputPulse);
  CHECK(triggers[2].kind == davis::TriggerKind::GeneratorRising);
  REQUIRE(b.events.size() == 1);
  CHECK(b.events[0] == Event{42'000, 9, 6, true});
  CHECK(c.row_only_glitches == 1);
  CHECK(c.bad_addresses == 1);
}

TEST_CASE("DAVIS decoder: random bytes never crash it, and what comes out keeps the stream contract", "[davis]") {
  std::mt19937 rng(7);
  std::vector<std::uint8_t> noise(4 << 20);
  for (auto& x : noise) x = static_cast<std::uint8_t>(rng());
  for (const auto& o : {davis::DecoderOptions{}, chip346()}) {
    davis::DavisDecoder d(o);
    Batch b;
    std::size_t at = 0;
    while (at < noise.size()) {
      const std::size_t n = std::min<std::size_t>(noise.size() - at, 1 + rng() % 9000);
      d.feed(std::span(noise.data() + at, n), b);
      at += n;
    }
    CHECK(d.counts().bytes == noise.size());
    CHECK(d.counts().words == noise.size() / 2);
    CHECK(d.counts().dropped() > 0);
    int outside = 0, back = 0;
    for (std::size_t i = 0; i < b.events.size(); ++i) {
      outside += b.events[i].x >= d.width() || b.events[i].y >= d.height();
      back += i > 0 && b.events[i].t < b.events[i - 1].t;
    }
    for (std::size_t i = 1; i < b.imu.size(); ++i) back += b.imu[i].t <= b.imu[i - 1].t;
    for (std::size_t i = 1; i < b.frames.size(); ++i) back += b.frames[i].t <= b.frames[i - 1].t;
    CHECK(outside == 0);
    CHECK(back == 0);
    for (const auto& s : b.imu) CHECK((s.acc.allFinite() && s.gyro.allFinite()));
  }
}

TEST_CASE("DAVIS protocol: bias encodings are libcaer's bit layouts", "[davis]") {
  // Coarse-fine: bit 0 enabled, 1 sexN, 2 typeNormal, 3 currentLevelNormal, 4-11 fine, 12-14 coarse.
  CHECK(davis::CoarseFineBias{4, 39, true, true, true, true}.encode() == 0x427F);
  CHECK(davis::CoarseFineBias{2, 58, true, false, true, true}.encode() == 0x23AD);
  CHECK(davis::CoarseFineBias{7, 255, false, false, false, false}.encode() == 0x7FF0);
  // Shifted source: mode bits 0-1, voltage level 2-3, ref 4-9, reg 10-15.
  CHECK(davis::ShiftedSourceBias{1, 33, 0, 0}.encode() == 0x8410);
  CHECK(davis::VdacBias{27, 6}.encode() == 27 + (6 << 6));
}

TEST_CASE("DAVIS protocol: default configuration, start and stop sequences", "[davis]") {
  const davis::DeviceSettings s;
  const auto c240 = davis::defaultConfiguration(davis::Chip::Davis240, s, 30.0);
  int biases = 0;
  for (const auto& step : c240) biases += step.module == davis::module::bias;
  CHECK(biases == 22);
  CHECK(c240[0] == davis::Step::write(5, 0, 0x427F));  // DiffBn first, CF_N(4, 39)
  auto find = [](const std::vector<davis::Step>& v, std::uint8_t m, std::uint8_t p) {
    for (const auto& x : v)
      if (x.kind == davis::Step::Write && x.module == m && x.param == p) return x.value;
    FAIL("no write to module " << int(m) << " parameter " << int(p));
    return 0u;
  };
  CHECK(find(c240, davis::module::aps, davis::param::aps_exposure) == 120'000);  // 4000 µs at 30 MHz
  CHECK(find(c240, davis::module::aps, davis::param::aps_frame_interval) == 1'200'000);
  CHECK(find(c240, davis::module::imu, davis::param::imu_accel_full_scale) == 1);
  CHECK(find(davis::defaultConfiguration(davis::Chip::Davis346, s, 30.0), davis::module::bias, 36) == 0x8410);  // SSN

  const auto start = davis::startSequence(s);
  REQUIRE(start.size() >= 6);
  CHECK(start[0] == davis::Step::write(davis::module::mux, davis::param::mux_run_chip, 1));
  CHECK(start[1] == davis::Step::wait(200));
  CHECK(start.back() == davis::Step::write(davis::module::extinput, davis::param::extinput_run_detector, 1));
  // Stop: the start's writes reversed, each to 0.
  std::vector<davis::Step> reversed;
  for (auto it = start.rbegin(); it != start.rend(); ++it)
    if (it->kind == davis::Step::Write) reversed.push_back(davis::Step::write(it->module, it->param, 0));
  CHECK(davis::stopSequence() == reversed);
  const auto halt = davis::haltSequence();
  CHECK(halt.back() == davis::Step::wait(10));
  CHECK_THROWS_WITH(davis::chipFromId(6), "DAVIS chip id 6 (DAVIS640) is not supported (efio supports DAVIS240A/B/C and DAVIS346A/B/C)");
  CHECK_THROWS_WITH(davis::chipFromName("dvxplorer"), "unknown DAVIS chip 'dvxplorer' (expected davis240c or davis346)");
}

TEST_CASE("DAVIS raw capture: a file decoded in batches equals the stream decoded at once", "[davis]") {
  DavisStream s;
  s.reset();
  for (int i = 0; i < 2000; ++i) {
    s.event(100 + i * 500, i % 240, (i / 240) % 180, i % 2);
    if (i % 2 == 0) s.imu(100 + i * 500 + 10, {std::int16_t(i), 0, 8192}, 0, {0, std::int16_t(-i), 0});
  }
  const auto path = efio::test::scratchDir("davis-raw") / "capture.raw";
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(s.bytes.data()), std::streamsize(s.bytes.size()));
  davis::RawCaptureOptions o;
  o.chunk_bytes = 777;  // words straddle chunks
  davis::RawCaptureSource source(path, o);
  CHECK(source.info().width == 240);
  std::vector<Duration> spans;
  Batch all;
  while (auto b = source.next()) {
    const auto span = timeSpan(*b);
    REQUIRE(span);
    spans.push_back(span->length());
    all.events.insert(all.events.end(), b->events.begin(), b->events.end());
    all.imu.insert(all.imu.end(), b->imu.begin(), b->imu.end());
  }
  const Batch whole = decode(s.bytes);
  CHECK(all.events == whole.events);
  CHECK(all.imu == whole.imu);
  REQUIRE(spans.size() >= 10);  // 1 s of data in batches of at least 50 ms, but the last
  for (std::size_t i = 0; i + 1 < spans.size(); ++i) CHECK(spans[i] >= milliseconds(50));
  CHECK(source.counts().dropped() == 0);
  CHECK_THROWS_WITH(davis::RawCaptureSource("/nonexistent/capture.raw"), "/nonexistent/capture.raw: cannot open");
}

TEST_CASE("DAVIS discovery without a camera gives the clear error", "[davis]") {
  if (!davis::listDavisDevices().empty()) {
    WARN("a DAVIS camera is plugged in; the no-camera error is not tested");
    return;
  }
  CHECK_THROWS_WITH(davis::DavisSource(), "no DAVIS camera found (vendor 0x152A, products 0x841A/0x841B)");
  davis::DavisOptions o;
  o.serial = "00000042";
  CHECK_THROWS_WITH(davis::DavisSource(o), "no DAVIS camera found (vendor 0x152A, products 0x841A/0x841B)");
}
