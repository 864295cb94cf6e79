// The sliding window on simulated IMU data and landmark observations with exact truth.
#include <ceres/solver.h>

#include "efio/backend/sliding_window.hpp"
#undef CHECK  // glog's CHECK, from Ceres

#include <catch2/catch.hpp>

#include <functional>
#include <random>

#include "efio/plugins/sim/simulator.hpp"

namespace {

struct Setup {
  efio::sim::MotionKind motion = efio::sim::MotionKind::SixDof;
  bool landmarks = true;
  Eigen::Vector3d acc_bias_error = Eigen::Vector3d::Zero();  ///< in the initial state
  /// The hold position given with a frame (none: no hold prior), from the true position.
  std::function<std::optional<Eigen::Vector3d>(const Eigen::Vector3d&)> hold;
};

struct Outcome {
  double worst_window = 0, worst_imu = 0;  ///< position error, m
  std::size_t frames_in_window = 0;
};

// 3 s with 40 ms frames: the window against dead reckoning from the same start.
Outcome runWindow(const Setup& setup) {
  efio::sim::SimParams p;
  p.trajectory.kind = setup.motion;
  p.trajectory.static_duration = 0.3;
  p.trajectory.ramp_duration = 0.3;
  p.trajectory.duration = 3.0;
  p.trajectory.start_amplitude = 0.6;
  p.events.enabled = false;
  p.frames.enabled = false;
  efio::sim::SimSource sim(p);
  std::vector<efio::ImuSample> imu;
  while (auto b = sim.next()) imu.insert(imu.end(), b->imu.begin(), b->imu.end());
  const auto& rig = p.rig;
  const auto& cam = rig.cameras.front();

  // Landmarks: a grid on the poster (y = 1.5 m).
  std::vector<Eigen::Vector3d> points;
  for (double x = -1.1; x <= 1.1; x += 0.1)
    for (double z = 0.2; z <= 1.8; z += 0.1) points.emplace_back(x, 1.5, z);

  std::mt19937_64 rng(4);
  std::normal_distribution<double> n(0.0, 1.0);
  efio::backend::CeresSlidingWindow window(rig, efio::backend::SlidingWindowParams{});
  const efio::Duration period = efio::milliseconds(40);
  efio::imu::NavState dead_reckoning;  // IMU alone, from the same start
  Outcome out;
  std::optional<efio::imu::NavState> last;
  for (std::size_t k = 0;; ++k) {
    const efio::Timestamp t = efio::milliseconds(300) + static_cast<efio::Timestamp>(k) * period;
    if (t > efio::milliseconds(2900)) break;
    const auto truth = sim.trajectory().at(t);
    efio::imu::NavState initial;
    std::optional<efio::imu::Preintegration> pi;
    if (!last) {  // the start: the true state (as static initialisation would give, up to yaw)
      initial.t = t;
      initial.T_W_B = truth.T_W_B;
      initial.v_W = truth.v_W;
      initial.bias.gyro = sim.gyroBias();
      initial.bias.acc = sim.accBias() + setup.acc_bias_error;
      dead_reckoning = initial;
    } else {
      std::vector<efio::ImuSample> segment;
      for (const auto& s : imu)
        if (s.t >= last->t && s.t <= t) segment.push_back(s);
      pi.emplace(rig.imu, last->bias, segment);
      initial = efio::imu::predict(*last, *pi);
      dead_reckoning = efio::imu::propagate(dead_reckoning, segment);
    }
    efio::backend::MotionHint hint;
    if (setup.hold) hint.hold = setup.hold(truth.T_W_B.translation());
    window.addFrame(k, initial, pi, k % 4 == 0, hint);
    const efio::SE3 T_C_W = (truth.T_W_B * cam.T_B_C).inverse();
    for (std::size_t j = 0; setup.landmarks && j < points.size(); ++j) {
      const auto px = cam.camera.project(T_C_W * points[j]);
      if (!px || !cam.camera.isInside(*px, 4.0)) continue;
      window.addObservation(k, 1, j, *px + 0.5 * Eigen::Vector2d(n(rng), n(rng)));
      if (!window.landmark(j)) window.setLandmark(j, points[j] + 0.03 * Eigen::Vector3d(n(rng), n(rng), n(rng)));
    }
    const auto summary = window.optimize();
    REQUIRE(summary.usable);
    last = window.state(k);
    REQUIRE(last);
    out.worst_window = std::max(out.worst_window, (last->T_W_B.translation() - truth.T_W_B.translation()).norm());
    out.worst_imu = std::max(out.worst_imu, (dead_reckoning.T_W_B.translation() - truth.T_W_B.translation()).norm());
  }
  out.frames_in_window = window.frameIds().size();
  INFO("worst position error: window " << out.worst_window << " m, IMU alone " << out.worst_imu << " m");
  return out;
}

}  // namespace

TEST_CASE("the sliding window with IMU and reprojection factors follows the true motion", "[backend][sim]") {
  const Outcome o = runWindow({});
  CHECK(o.worst_window < 0.02);
  CHECK(o.worst_window < 0.5 * o.worst_imu);
  CHECK(o.frames_in_window <= 3 + 5);
}

TEST_CASE("the hold prior keeps a hovering body in place where the IMU alone drifts", "[backend][sim]") {
  Setup s;
  s.motion = efio::sim::MotionKind::Hover;
  s.landmarks = false;  // no parallax, no landmarks
  s.acc_bias_error = {0.05, -0.03, 0.02};
  s.hold = [start = std::optional<Eigen::Vector3d>()](const Eigen::Vector3d& p) mutable {
    if (!start) start = p;  // where the hover began
    return start;
  };
  const Outcome held = runWindow(s);
  s.hold = nullptr;
  const Outcome free = runWindow(s);
  INFO("hover, worst position error: held " << held.worst_window << " m, free " << free.worst_window << " m");
  CHECK(held.worst_window < 0.01);  // the vibration is 2 mm
  CHECK(free.worst_window > 0.05);  // 0.06 m/s² of bias error over 2.6 s
}

TEST_CASE("a mistaken hold gives way to the landmarks", "[backend][sim]") {
  Setup s;
  s.hold = [](const Eigen::Vector3d& p) { return Eigen::Vector3d(p + Eigen::Vector3d(0.3, 0, 0)); };
  const Outcome o = runWindow(s);
  INFO("worst position error " << o.worst_window << " m with every hold 0.3 m off");
  CHECK(o.worst_window < 0.02);
}
