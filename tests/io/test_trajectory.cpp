#include <catch2/catch.hpp>

#include <fstream>

#include "efio/io/trajectory.hpp"
#include "../test_helpers.hpp"

using efio::io::readTrajectory;

TEST_CASE("trajectories round-trip through the text format", "[trajectory]") {
  const auto dir = efio::test::scratchDir("trajectory");
  efio::io::Trajectory traj;
  for (int i = 0; i < 50; ++i)
    traj.push_back({1'403'636'580'000'000'000 + i * 4'166'667,
                    efio::SE3(efio::SO3::exp(efio::test::randomVector()), efio::test::randomVector())});
  const std::string path = (dir / "traj.txt").string();
  efio::io::writeTrajectory(path, traj);
  const auto back = readTrajectory(path);
  REQUIRE(back.size() == traj.size());
  for (std::size_t i = 0; i < traj.size(); ++i) {
    CHECK(back[i].t == traj[i].t);
    CHECK((back[i].pose.translation() - traj[i].pose.translation()).norm() < 1e-8);
    CHECK((back[i].pose.so3().inverse() * traj[i].pose.so3()).log().norm() < 1e-8);
  }
}

TEST_CASE("malformed trajectory lines name the file and line", "[trajectory]") {
  const auto dir = efio::test::scratchDir("trajectory-bad");
  const std::string path = (dir / "gt.txt").string();
  auto write = [&](const std::string& text) { std::ofstream(path) << text; };
  const std::string good = "1.0 0 0 0 0 0 0 1\n";

  write("# header\n" + good + "2.0 0 0 0 0 0 1\n");
  CHECK_THROWS_WITH(readTrajectory(path), path + ":3: expected 8 numbers: t px py pz qx qy qz qw");
  write(good + "abc 0 0 0 0 0 0 1\n");
  CHECK_THROWS_WITH(readTrajectory(path), path + ":2: expected a timestamp in seconds");
  write(good + "0.5 0 0 0 0 0 0 1\n");
  CHECK_THROWS_WITH(readTrajectory(path), path + ":2: timestamp not after the previous line's");
  write(good + "2.0 0 0 0 0 0 0 2\n");
  CHECK_THROWS_WITH(readTrajectory(path), path + ":2: quaternion is not of unit norm");
  write(good + "2.0 nan 0 0 0 0 0 1\n");
  CHECK_THROWS_WITH(readTrajectory(path), path + ":2: non-finite number");
  CHECK_THROWS_WITH(readTrajectory((dir / "missing.txt").string()), (dir / "missing.txt").string() + ": cannot open file");
}
