// efio_run as a user runs it: the files it writes, and its errors.
#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>

#include "efio/io/trajectory.hpp"
#include "../test_helpers.hpp"

namespace fs = std::filesystem;

namespace {

using Run = efio::test::ProgramRun;
Run efioRun(const std::string& args) { return efio::test::runProgram(EFIO_RUN_BIN, args); }
std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("efio_run on the built-in sequence writes every report file, consistently", "[e2e][programs]") {
  const fs::path out = efio::test::scratchDir("efio_run");
  const Run r = efioRun("--sim-duration 5 --mode fi --out " + out.string());
  INFO(r.output);
  REQUIRE(r.status == 0);
  CHECK(r.output.find("mean err %") != std::string::npos);
  const fs::path d = out / "fi";
  for (const char* f : {"trajectory.txt", "stamped_traj_estimate.txt", "stamped_groundtruth.txt", "eval_cfg.yaml", "metrics.json",
                        "timing.json", "trajectory_top.png", "position_error.png", "relative_error.png"})
    CHECK(fs::exists(d / f));
  const auto trajectory = efio::io::readTrajectory((d / "trajectory.txt").string());
  const std::string metrics = slurp(d / "metrics.json");
  // metrics.json counts the poses of trajectory.txt within the ground truth's span.
  const auto at = metrics.find("\"poses\": ");
  REQUIRE(at != std::string::npos);
  const std::size_t poses = std::stoul(metrics.substr(at + 9));
  CHECK(poses <= trajectory.size());
  CHECK(poses + 2 >= trajectory.size());
  CHECK(slurp(d / "timing.json").find("\"frames\": " + std::to_string(trajectory.size()) + ",") != std::string::npos);
  CHECK(slurp(d / "eval_cfg.yaml").find("align_type: se3") != std::string::npos);
}

TEST_CASE("efio_run stops with one clear line on bad input", "[e2e][programs]") {
  const fs::path dir = efio::test::scratchDir("efio_run_errors");
  {
    std::ofstream(dir / "p.yaml") << "backend.frames: 3\nbackend.nonsense: 1\n";
    const Run r = efioRun("--params " + (dir / "p.yaml").string());
    CHECK(r.status == 1);
    CHECK(r.output == "efio_run: " + (dir / "p.yaml").string() +
                          ":2: unknown parameter 'backend.nonsense' (efio_run --print-params lists them)\n");
  }
  {
    const Run r = efioRun("--mode xyz");
    CHECK(r.status == 1);
    CHECK(r.output == "efio_run: --mode must be efi, ei, fi or all, not 'xyz'\n");
  }
  {
    const Run r = efioRun("--dataset " + (dir / "missing").string());
    CHECK(r.status == 1);
    CHECK(r.output == "efio_run: " + (dir / "missing").string() +
                          ": no calibration found (give --calib; the folder has no camchain-imucam.yaml or calib.txt)\n");
  }
  {
    const Run r = efioRun("--print-params");
    CHECK(r.status == 0);
    CHECK(r.output.find("backend.frames: 3") != std::string::npos);
  }
}
