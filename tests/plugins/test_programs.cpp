// The command-line programs (efio_inspect, efio_render) as a user runs them: output and exit status.
#include <catch2/catch.hpp>

#include <fstream>

#include <opencv2/core.hpp>

#include "efio/core/memory_source.hpp"
#include "efio/plugins/davis/decoder.hpp"
#include "efio/plugins/ecd/ecd_source.hpp"
#include "efio/plugins/ecd/ecd_writer.hpp"
#include "davis_stream.hpp"
#include "../test_helpers.hpp"

namespace fs = std::filesystem;

namespace {

using Run = efio::test::ProgramRun;

Run inspect(const std::string& args) { return efio::test::runProgram(EFIO_INSPECT_BIN, args); }
Run render(const std::string& args) { return efio::test::runProgram(EFIO_RENDER_BIN, args); }

fs::path sequenceWithGap() {
  const auto dir = efio::test::scratchDir("inspect");
  efio::ecd::EcdWriter w(dir);
  efio::Batch b;
  for (int i = 0; i < 2000; ++i) {
    const efio::Timestamp t = 1'000'000'000 + i * 1'000'000LL + (i >= 1000 ? 300'000'000 : 0);  // 0.3 s gap
    b.imu.push_back({t, Eigen::Vector3d(0, 0, 9.81), Eigen::Vector3d::Zero()});
    b.events.push_back({t, 5, 6, true});
  }
  w.write(b);
  return dir;
}

}  // namespace

TEST_CASE("efio_inspect prints counts, times, rates and gaps per stream", "[inspect]") {
  const auto dir = sequenceWithGap();
  const Run r = inspect(dir.string());
  INFO(r.output);
  CHECK(r.status == 0);
  CHECK_THAT(r.output, Catch::Contains("imu                   2000      1.000000000      3.299000000"));
  CHECK_THAT(r.output, Catch::Contains("median period 0.001000000 s, 1 gap(s) > 0.010000 s"));
  CHECK_THAT(r.output, Catch::Contains("gap of 0.301000 s after t = 1.999000000"));
  CHECK_THAT(r.output, Catch::Contains("frames              absent"));
  CHECK_THAT(r.output, Catch::Contains("imu mean |acc| 9.81 m/s^2, mean |gyro| 0.000 rad/s"));
}

TEST_CASE("efio_inspect reports event gaps longer than 10 ms only", "[inspect]") {
  // Events 1 µs apart, then 26 µs (no gap that matters), then 20 ms (one that does).
  const auto dir = efio::test::scratchDir("inspect-events");
  {
    efio::ecd::EcdWriter w(dir);  // written out when it goes
    efio::Batch b;
    efio::Timestamp t = 1'000'000'000;
    for (int i = 0; i < 3000; ++i) {
      t += i == 1000 ? 26'000 : i == 2000 ? 20'000'000 : 1'000;
      b.events.push_back({t, 5, 6, true});
    }
    for (int i = 0; i < 100; ++i) b.imu.push_back({1'000'000'000 + i * 1'000'000LL, Eigen::Vector3d(0, 0, 9.81), Eigen::Vector3d::Zero()});
    w.write(b);
  }
  const Run r = inspect(dir.string());
  INFO(r.output);
  CHECK(r.status == 0);
  CHECK_THAT(r.output, Catch::Contains("median period 0.000001000 s, 1 gap(s) > 0.010000 s"));
  CHECK_THAT(r.output, Catch::Contains("gap of 0.020000 s after t = 1.002025000"));
}

TEST_CASE("efio_inspect on bad input exits non-zero with one line naming file and line", "[inspect]") {
  const auto dir = sequenceWithGap();
  std::ofstream(dir / "imu.txt", std::ios::app) << "9.0 0 0 nan 0 0 0\n";
  const Run r = inspect(dir.string());
  CHECK(r.status == 1);
  CHECK(r.output == "efio_inspect: " + (dir / "imu.txt").string() + ":2001: NaN or infinite value\n");
  const Run missing = inspect("/nonexistent/efio-data");
  CHECK(missing.status == 1);
  CHECK(missing.output == "efio_inspect: /nonexistent/efio-data: no such file or directory\n");
}

namespace {

double ratioOf(const std::string& output) {
  const auto at = output.find("ratio ");
  REQUIRE(at != std::string::npos);
  return std::stod(output.substr(at + 6));
}

}  // namespace

TEST_CASE("efio_render on real rotation excerpts: the IMU's angular velocity sharpens, its opposite blurs",
          "[render][real-data]") {
  const fs::path root = efio::test::sourcePath("../shared/reference/real-data/ecd-rotation-excerpts");
  if (!fs::exists(root)) {
    WARN("real-data excerpts not found beside the checkout; skipped");
    return;
  }
  // (sequence, the least gain expected): boxes_rotation spans only 13 ms, shapes 99 ms.
  for (const auto& [name, gain] : {std::pair<std::string, double>{"boxes_rotation", 1.05}, {"shapes_rotation", 1.5}}) {
    const fs::path dir = root / name;
    std::ifstream motion(dir / "motion.txt");
    double wx, wy, wz;
    motion >> wx >> wy >> wz;
    const auto out = efio::test::scratchDir("render-" + name) / "frame.png";
    const std::string common = "--events " + (dir / "events.txt").string() + " --calib " + (dir / "calib.txt").string() +
                               " --count 100000 --out " + out.string() + " --angular-velocity ";
    for (const char* path : {"", " --exact"}) {
      const Run right = render(common + std::to_string(wx) + " " + std::to_string(wy) + " " + std::to_string(wz) + path);
      const Run wrong = render(common + std::to_string(-wx) + " " + std::to_string(-wy) + " " + std::to_string(-wz) + path);
      INFO(name << path << "\n" << right.output << wrong.output);
      REQUIRE(right.status == 0);
      CHECK(ratioOf(right.output) > gain);
      CHECK(ratioOf(wrong.output) < 0.9);
      CHECK(fs::file_size(out) > 1000);
    }
  }
}

TEST_CASE("efio_render rejects bad arguments with one clear line", "[render]") {
  CHECK(render("--events x").output == "efio_render: --events, --calib and --out are required (see --help)\n");
  CHECK(render("--events x --calib y --out z --depth 0").output == "efio_render: --depth must be positive\n");
  CHECK(render("--events x --calib y --out z.jpg").output == "efio_render: --out must name a .png file (the frame is written as PNG)\n");
  CHECK(render("--events /nonexistent/events.txt --calib /nonexistent/calib.txt --out z.png").output ==
        "/nonexistent/calib.txt: cannot open file\n");
}

TEST_CASE("efio_inspect reads the real AEDAT 4.0 recording", "[inspect][aedat][real-data]") {
  const auto r = inspect(efio::test::sourcePath("tests/data/aedat4-davis346/davis.aedat4"));
  INFO(r.output);
  CHECK(r.status == 0);
  CHECK_THAT(r.output, Catch::Contains("sensor 346x260"));
  CHECK_THAT(r.output, Catch::Matches("[\\s\\S]*\nevents +117667 [\\s\\S]*"));
  CHECK_THAT(r.output, Catch::Matches("[\\s\\S]*\nimu +130 [\\s\\S]*"));
  CHECK_THAT(r.output, Catch::Matches("[\\s\\S]*\nframes +3 [\\s\\S]*"));
}

namespace {
Run record(const std::string& args) { return efio::test::runProgram(EFIO_RECORD_BIN, args); }
}  // namespace

TEST_CASE("efio_record --raw-in decodes a DAVIS346 capture to an ECD folder the ECD plugin reads back", "[record][davis]") {
  // 0.5 s: events everywhere on the sensor, IMU at 1 kHz, frames at 25 Hz, a timestamp reset.
  efio::test::DavisStream s;
  s.reset();
  for (int ms = 0; ms < 500; ++ms) {
    for (int k = 0; k < 20; ++k) s.event(ms * 1000 + k * 37, (ms * 13 + k * 17) % 346, (ms * 7 + k * 11) % 260, k % 3 == 0);
    s.imu(ms * 1000 + 900, {std::int16_t(ms), std::int16_t(-ms), 8192}, 0, {std::int16_t(3 * ms), 0, -100});
    if (ms % 40 == 0)
      s.frame(ms * 1000 + 901, ms * 1000 + 902, ms * 1000 + 903, 346, 260, [](int, int) { return 700; },
              [ms](int x, int y) { return 700 - (x + y + ms) % 512; });
  }
  const auto dir = efio::test::scratchDir("record-raw");
  const auto raw = dir / "capture.raw";
  std::ofstream(raw, std::ios::binary).write(reinterpret_cast<const char*>(s.bytes.data()), std::streamsize(s.bytes.size()));
  const Run r = record("--raw-in " + raw.string() + " --chip davis346 --out " + (dir / "ecd").string());
  INFO(r.output);
  REQUIRE(r.status == 0);
  CHECK_THAT(r.output, Catch::Contains("10000 events, 13 frames, 500 IMU samples over 0.500 s"));

  efio::davis::DecoderOptions o;
  o.chip = efio::davis::Chip::Davis346;
  efio::davis::DavisDecoder d(o);
  efio::Batch expected;
  d.feed(s.bytes, expected);
  efio::ecd::EcdSource ecd(dir / "ecd");
  const efio::Batch got = efio::readAll(ecd);
  CHECK(got.events == expected.events);
  REQUIRE(got.imu.size() == expected.imu.size());
  for (std::size_t i = 0; i < got.imu.size(); ++i) {
    CHECK(got.imu[i].t == expected.imu[i].t);
    CHECK((got.imu[i].acc - expected.imu[i].acc).norm() < 1e-12);
    CHECK((got.imu[i].gyro - expected.imu[i].gyro).norm() < 1e-12);
  }
  REQUIRE(got.frames.size() == expected.frames.size());
  for (std::size_t i = 0; i < got.frames.size(); ++i) {
    CHECK(got.frames[i].t == expected.frames[i].t);
    CHECK(cv::norm(got.frames[i].image, expected.frames[i].image, cv::NORM_INF) == 0);
  }
}

TEST_CASE("efio_record rejects bad arguments and bad captures with one clear line", "[record][davis]") {
  CHECK(record("--out x").output == "efio_record: give either --davis or --raw-in FILE (see --help)\n");
  CHECK(record("--raw-in x --out y").output == "efio_record: --raw-in needs --chip davis240c or davis346\n");
  CHECK(record("--raw-in /nonexistent/c.raw --chip davis346 --out " + efio::test::scratchDir("record-bad").string()).output ==
        "efio_record: /nonexistent/c.raw: cannot open\n");
  CHECK(record("--raw-in x --chip edvs --out y").output ==
        "efio_record: unknown DAVIS chip 'edvs' (expected davis240c or davis346)\n");
  const Run live = record("--davis --out " + efio::test::scratchDir("record-live").string());
  CHECK(live.status == 1);
  CHECK(live.output == "efio_record: no DAVIS camera found (vendor 0x152A, products 0x841A/0x841B)\n");
}

TEST_CASE("efio_inspect gives the upstream counts of the real ROS 1 and ROS 2 bags", "[inspect][real-data]") {
  const fs::path real = efio::test::sourcePath("../shared/reference/real-data");
  struct Case {
    fs::path path;
    const char* events;
    const char* packets;
  };
  const Case cases[] = {
      {real / "rosbag-event-packet/test_events_1.bag", "events 125183 ON, 218291 OFF", "event packets 517; triggers 2079 rising, 2078 falling"},
      {real / "rosbag2-event-packet/test_events_1", "events 125183 ON, 218291 OFF", "event packets 517; triggers 2079 rising, 2078 falling"},
      {real / "rosbag2-event-packet/test_events_2", "events 211043 ON, 360223 OFF", "event packets 100; triggers 0 rising, 0 falling"},
  };
  for (const Case& c : cases) {
    if (!fs::exists(c.path)) {
      WARN(c.path << " not found beside the checkout; skipped");
      continue;
    }
    const Run r = inspect(c.path.string());
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains(c.events));
    CHECK_THAT(r.output, Catch::Contains(c.packets));
  }
}
