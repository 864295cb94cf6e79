// The dynamic initialisation on exact kinematics: bearings of random points seen from a
// moving camera (with pixel-level noise) and the IMU that the motion implies.
#include "efio/estimator/dynamic_init.hpp"
#undef CHECK  // glog's CHECK, from Ceres

#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <functional>
#include <random>

#include "efio/plugins/sim/trajectory.hpp"

using namespace efio;
using estimator::DynamicInitializer;

namespace {

struct Motion {
  std::function<sim::Kinematics(double)> at;
};

struct Outcome {
  DynamicInitializer::Status status = DynamicInitializer::Status::Collecting;
  std::string reason;
  double after = 0;  // s of data when it initialised
  double noise = 0;  // the bearings' noise it measured, in bearing_sigma
  imu::NavState state, truth;
};

// Which camera sees the points (the rig's index: 0 events, 1 frames), and how many.
struct Points {
  std::size_t count = 150;
  std::function<std::size_t(std::size_t)> camera = [](std::size_t) { return std::size_t{1}; };
  double spread = 1.0;  // of the field of view they start in
};

// Feeds frames at 24 Hz and the IMU at 1 kHz from t0 for up to `seconds`.
Outcome run(const Motion& m, double t0, double seconds, unsigned seed, double noise_rad = 0.001, const Points& pts = {}) {
  const SE3 T_B_C(SO3::exp(Eigen::Vector3d(0.01, -0.02, 0.015)), Eigen::Vector3d(0.02, -0.01, 0.005));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> n(0, noise_rad);
  // Points in front of the first camera, 1-4 m away.
  const std::array<SE3, 2> T_B_Cs = {SE3(), T_B_C};
  std::vector<Eigen::Vector3d> points;
  for (std::size_t i = 0; i < pts.count; ++i) {
    const double z = 1.0 + 1.5 * (u(rng) + 1);
    const SE3 T_W_C0 = m.at(t0).T_W_B * T_B_Cs.at(pts.camera(i));
    points.push_back(T_W_C0 * Eigen::Vector3d(pts.spread * 0.8 * z * u(rng), pts.spread * 0.6 * z * u(rng), z));
  }
  const auto imuAt = [&](double t) {
    const sim::Kinematics k = m.at(t);
    ImuSample s;
    s.t = secondsToNs(t);
    s.acc = k.T_W_B.so3().inverse() * (k.a_W - imu::gravityWorld());
    s.gyro = k.omega_B;
    return s;
  };
  DynamicInitializer init(camera::ImuNoise{}, T_B_Cs);
  Outcome out;
  const double frame_dt = 1.0 / 24;
  for (int f = 0; f * frame_dt <= seconds; ++f) {
    const double t = t0 + f * frame_dt;
    std::vector<ImuSample> imu;
    if (f > 0)
      for (int k = 0; k <= 42; ++k) imu.push_back(imuAt(t - frame_dt + k * frame_dt / 42));
    std::vector<DynamicInitializer::Bearing> bearings;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const std::size_t c = pts.camera(i);
      const Eigen::Vector3d q = (m.at(t).T_W_B * T_B_Cs.at(c)).inverse() * points[i];
      if (q.z() < 0.1 || std::abs(q.x() / q.z()) > 0.9 || std::abs(q.y() / q.z()) > 0.7) continue;  // in view
      bearings.push_back({i, (q.normalized() + Eigen::Vector3d(n(rng), n(rng), n(rng))).normalized(), c});
    }
    out.status = init.addFrame(secondsToNs(t), imu, bearings);
    out.reason = init.reason();
    out.noise = init.measuredNoise();
    if (out.status == DynamicInitializer::Status::Initialized) {
      out.after = t - t0;
      out.state = init.state();
      const sim::Kinematics k = m.at(t);
      out.truth.T_W_B = k.T_W_B;
      out.truth.v_W = k.v_W;
      break;
    }
  }
  return out;
}

// The angle between the estimated and true gravity directions in the body frame (rad).
double tiltError(const Outcome& o) {
  const Eigen::Vector3d up = o.state.T_W_B.so3().inverse() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_true = o.truth.T_W_B.so3().inverse() * Eigen::Vector3d::UnitZ();
  return std::acos(std::clamp(up.dot(up_true), -1.0, 1.0));
}

}  // namespace

TEST_CASE("dynamic initialisation: hand-held 6-DoF motion started at full speed", "[dynamic-init]") {
  for (unsigned seed : {1u, 2u, 3u}) {
    sim::TrajectoryParams tp;
    tp.seed = seed;
    const sim::Trajectory traj(SE3(), tp);
    const Outcome o = run({[&](double t) { return traj.at(secondsToNs(t)); }}, 5.0, 2.0, seed);
    INFO("seed " << seed << ": " << o.reason);
    REQUIRE(o.status == DynamicInitializer::Status::Initialized);
    CHECK(o.after <= 1.0);
    // W's heading is the first frame's: compare what does not depend on it.
    CHECK(tiltError(o) < 0.01);                                    // rad
    CHECK(std::abs(o.state.v_W.norm() - o.truth.v_W.norm()) < 0.03);  // m/s
    CHECK(std::abs(o.state.v_W.z() - o.truth.v_W.z()) < 0.03);
    CHECK(o.truth.v_W.norm() > 0.1);  // it was moving
  }
}

TEST_CASE("dynamic initialisation measures the bearings' noise from its residuals", "[dynamic-init]") {
  sim::TrajectoryParams tp;
  tp.seed = 4;
  const sim::Trajectory traj(SE3(), tp);
  const double sigma = estimator::DynamicInitParams{}.bearing_sigma[1];  // the bearings are the frames'
  for (const double noise : {0.0005, 0.001, 0.0018}) {
    const Outcome o = run({[&](double t) { return traj.at(secondsToNs(t)); }}, 5.0, 2.0, 4, noise);
    INFO("noise " << noise << " rad: " << o.reason);
    REQUIRE(o.status == DynamicInitializer::Status::Initialized);
    // Never much below the true noise (the start would claim too small a σ), and at most 30 %
    // above it: the residuals are the linear solution's, not the refined one's.
    CHECK(o.noise > 0.9 * noise / sigma);
    CHECK(o.noise < 1.3 * noise / sigma);
  }
}

TEST_CASE("dynamic initialisation needs 20 event points or 8 frame points, or a mix", "[dynamic-init]") {
  sim::TrajectoryParams tp;
  tp.seed = 5;
  const sim::Trajectory traj(SE3(), tp);
  const Motion m{[&](double t) { return traj.at(secondsToNs(t)); }};
  // Points near the middle of the view, so that all of them stay in it and gain parallax.
  const auto outcome = [&](std::size_t events, std::size_t frames) {
    Points pts;
    pts.count = events + frames;
    pts.camera = [events](std::size_t i) { return i < events ? std::size_t{0} : std::size_t{1}; };
    pts.spread = 0.3;
    return run(m, 5.0, 2.0, 5, 0.001, pts);
  };
  struct Case {
    std::size_t events, frames;
    bool initialises;
    const char* reason;  // what it waits for
  };
  for (const Case& c : {Case{0, 10, true, ""}, Case{0, 6, false, "6 tracked points moved 1.7 deg or more, 8 are needed"},
                        Case{24, 0, true, ""}, Case{16, 0, false, "16 tracked points moved 1.7 deg or more, 20 are needed"},
                        Case{12, 4, true, ""},  // 12/20 + 4/8 = 1.1
                        Case{10, 3, false, "13 tracked points moved 1.7 deg or more (10 event, 3 frame), 20 event or 8 frame points (or a mix) are needed"},
                        Case{0, 0, false, "0 tracked points moved 1.7 deg or more (0 event, 0 frame), 20 event or 8 frame points (or a mix) are needed"}}) {
    const Outcome o = outcome(c.events, c.frames);
    INFO(c.events << " event and " << c.frames << " frame points: " << o.reason);
    if (c.initialises) {
      REQUIRE(o.status == DynamicInitializer::Status::Initialized);
      CHECK(tiltError(o) < 0.02);
      CHECK(std::abs(o.state.v_W.norm() - o.truth.v_W.norm()) < 0.05);
    } else {
      CHECK(o.status == DynamicInitializer::Status::Waiting);
      CHECK(o.reason == std::string("waiting for parallax: ") + c.reason);
    }
  }
}

TEST_CASE("dynamic initialisation waits through a pure rotation", "[dynamic-init]") {
  const auto R = [](double t) { return SO3::exp(Eigen::Vector3d(0.15 * std::sin(2 * t), 0.4 * std::cos(1.3 * t), 0.2 * t)); };
  const Motion rotation{[&](double t) {
    sim::Kinematics k;
    k.T_W_B = SE3(R(t), Eigen::Vector3d::Zero());
    k.v_W.setZero();
    k.a_W.setZero();
    const double h = 1e-6;  // ω_B by central difference: the test needs only consistency
    k.omega_B = (R(t - h).inverse() * R(t + h)).log() / (2 * h);
    return k;
  }};
  const Outcome o = run(rotation, 0.0, 2.0, 7);
  CHECK(o.status == DynamicInitializer::Status::Waiting);
  CHECK_THAT(o.reason, Catch::Contains("waiting for parallax"));
}

TEST_CASE("dynamic initialisation waits at constant velocity: the scale is free", "[dynamic-init]") {
  const Motion straight{[](double t) {
    sim::Kinematics k;
    k.T_W_B = SE3(SO3(), Eigen::Vector3d(0.4 * t, 0.1 * t, 0.05 * t));
    k.v_W = Eigen::Vector3d(0.4, 0.1, 0.05);
    k.a_W.setZero();
    k.omega_B.setZero();
    return k;
  }};
  const Outcome o = run(straight, 0.0, 2.0, 8);
  CHECK(o.status == DynamicInitializer::Status::Waiting);
  CHECK_THAT(o.reason, Catch::Contains("waiting for acceleration"));
}
