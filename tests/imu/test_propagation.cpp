#include <catch2/catch.hpp>

#include "efio/imu/propagation.hpp"
#include "imu_test_motion.hpp"

using efio::imu::NavState;

namespace {
NavState trueState(const efio::test::CircleMotion& m, double t) {
  NavState s;
  s.t = efio::secondsToNs(t);
  s.T_W_B = efio::SE3(m.rotation(t), m.position(t));
  s.v_W = m.velocity(t);
  return s;
}
double poseError(const efio::SE3& a, const efio::SE3& b) {
  return (a.translation() - b.translation()).norm() + (a.so3().inverse() * b.so3()).log().norm();
}
}  // namespace

TEST_CASE("direct propagation follows an analytic 6-DoF trajectory", "[imu]") {
  const efio::test::CircleMotion motion;
  const auto samples = motion.samples(0.5, 1.5);
  const NavState end = efio::imu::propagate(trueState(motion, 0.5), samples);
  const NavState truth = trueState(motion, 1.5);
  CHECK(end.t == truth.t);
  CHECK((end.T_W_B.translation() - truth.T_W_B.translation()).norm() < 1e-5);
  CHECK((end.v_W - truth.v_W).norm() < 1e-5);
  CHECK((end.T_W_B.so3().inverse() * truth.T_W_B.so3()).log().norm() < 1e-6);
}

TEST_CASE("prediction through preintegration equals direct propagation", "[imu]") {
  const efio::test::CircleMotion motion;
  const auto samples = motion.samples(0.3, 0.6);
  NavState start = trueState(motion, 0.3);
  start.bias.gyro = Eigen::Vector3d(0.01, 0.0, -0.01);
  start.bias.acc = Eigen::Vector3d(0.05, -0.02, 0.1);
  const efio::imu::Preintegration pi(efio::camera::ImuNoise{}, start.bias, samples);
  const NavState a = efio::imu::predict(start, pi);
  const NavState b = efio::imu::propagate(start, samples);
  CHECK(a.t == b.t);
  CHECK(poseError(a.T_W_B, b.T_W_B) < 1e-10);
  CHECK((a.v_W - b.v_W).norm() < 1e-10);
}

TEST_CASE("window motion gives relative poses inside the window", "[imu]") {
  const efio::test::CircleMotion motion;
  const auto samples = motion.samples(1.0, 1.05);
  const NavState start = trueState(motion, 1.0);
  for (const auto& m : {efio::imu::WindowMotion::integrate(start, samples),
                        efio::imu::WindowMotion::preintegrate(start, samples, efio::camera::ImuNoise{})}) {
    REQUIRE(m.poses().size() == samples.size());
    CHECK(m.begin() == samples.front().t);
    CHECK(m.end() == samples.back().t);
    for (double t : {1.0, 1.0123456, 1.03, 1.05}) {
      const efio::SE3 expected = trueState(motion, 1.05).T_W_B.inverse() * trueState(motion, t).T_W_B;
      CHECK(poseError(m.relative(efio::secondsToNs(1.05), efio::secondsToNs(t)), expected) < 1e-6);
    }
    // Clamped before the window (not exactly 0 where the compiler fuses multiply-adds: aarch64).
    CHECK(poseError(m.poseAt(0), start.T_W_B) < 1e-12);
  }
}
