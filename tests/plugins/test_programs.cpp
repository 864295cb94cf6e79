// The command-line programs (efio_inspect, efio_render) as a user runs them: output and exit status.
#include <catch2/catch.hpp>

#include <fstream>

#include "efio/plugins/ecd/ecd_writer.hpp"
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
  CHECK_THAT(r.output, Catch::Contains("median period 0.001000000 s, 1 gap(s) > 10x"));
  CHECK_THAT(r.output, Catch::Contains("gap of 0.301000 s after t = 1.999000000"));
  CHECK_THAT(r.output, Catch::Contains("frames              absent"));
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
  CHECK(render("--events /nonexistent/events.txt --calib /nonexistent/calib.txt --out z").output ==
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
