// efio_inspect as a user runs it: its output and exit status on good and bad input.
#include <catch2/catch.hpp>

#include <array>
#include <cstdio>
#include <fstream>
#include <sys/wait.h>

#include "efio/plugins/ecd/ecd_writer.hpp"
#include "../test_helpers.hpp"

namespace fs = std::filesystem;

namespace {

struct Run {
  int status;
  std::string output;  // stdout and stderr
};

Run inspect(const std::string& args) {
  const std::string command = std::string(EFIO_INSPECT_BIN) + " " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  REQUIRE(pipe);
  Run r{0, ""};
  std::array<char, 4096> buf;
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), pipe)) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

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
