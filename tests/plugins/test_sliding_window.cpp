// The sliding window on simulated IMU data and landmark observations with exact truth.
#include <ceres/solver.h>

#include "efio/backend/sliding_window.hpp"
#undef CHECK  // glog's CHECK, from Ceres

#include <catch2/catch.hpp>

#include <random>

#include "efio/plugins/sim/simulator.hpp"

TEST_CASE("the sliding window with IMU and reprojection factors follows the true motion", "[backend][sim]") {
  efio::sim::SimParams p;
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
  efio::backend::SlidingWindowParams wp;
  efio::backend::CeresSlidingWindow window(rig, wp);
  const efio::Duration period = efio::milliseconds(40);
  efio::imu::NavState dead_reckoning;  // IMU alone, from the same start
  double worst_window = 0, worst_imu = 0;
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
      initial.bias.acc = sim.accBias();
      dead_reckoning = initial;
    } else {
      std::vector<efio::ImuSample> segment;
      for (const auto& s : imu)
        if (s.t >= last->t && s.t <= t) segment.push_back(s);
      pi.emplace(rig.imu, last->bias, segment);
      initial = efio::imu::predict(*last, *pi);
      dead_reckoning = efio::imu::propagate(dead_reckoning, segment);
    }
    window.addFrame(k, initial, pi, k % 4 == 0);
    const efio::SE3 T_C_W = (truth.T_W_B * cam.T_B_C).inverse();
    for (std::size_t j = 0; j < points.size(); ++j) {
      const auto px = cam.camera.project(T_C_W * points[j]);
      if (!px || !cam.camera.isInside(*px, 4.0)) continue;
      window.addObservation(k, 1, j, *px + 0.5 * Eigen::Vector2d(n(rng), n(rng)));
      if (!window.landmark(j)) window.setLandmark(j, points[j] + 0.03 * Eigen::Vector3d(n(rng), n(rng), n(rng)));
    }
    const auto summary = window.optimize();
    REQUIRE(summary.usable);
    last = window.state(k);
    REQUIRE(last);
    worst_window = std::max(worst_window, (last->T_W_B.translation() - truth.T_W_B.translation()).norm());
    worst_imu = std::max(worst_imu, (dead_reckoning.T_W_B.translation() - truth.T_W_B.translation()).norm());
  }
  INFO("worst position error: window " << worst_window << " m, IMU alone " << worst_imu << " m");
  CHECK(worst_window < 0.02);
  CHECK(worst_window < 0.5 * worst_imu);
  CHECK(window.frameIds().size() <= 3 + 5);
}
