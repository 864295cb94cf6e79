// The sliding window on simulated IMU data and landmark observations with exact truth.
#include <ceres/solver.h>

#include "efio/backend/sliding_window.hpp"
#undef CHECK  // glog's CHECK, from Ceres

#include <catch2/catch.hpp>

#include <algorithm>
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
  /// The observations as an event camera with this latency (s) gives them: each landmark
  /// where it was that long before the frame, with the image velocity then.
  std::optional<double> event_latency;
  bool estimate_latency = true;
  double latency_gain = efio::backend::SlidingWindowParams{}.latency_gain;
  double min_latency = efio::backend::SlidingWindowParams{}.min_latency;
  /// No observation from this time on (the lights go out), s; with `keep_last_lit` the
  /// frame before is kept as a keyframe, as the estimator does (KeyframeSelector::keepPrevious).
  double dark_from = 1e9;
  bool keep_last_lit = false;
};

struct Outcome {
  double worst_window = 0, worst_imu = 0;  ///< position error, m
  double worst_late = 0;                   ///< the window's, in the last 0.5 s
  std::size_t frames_in_window = 0;
  double latency = 0;  ///< the events' latency the window estimated at the end, s
  double worst_dark = 0;   ///< the window's position error in the dark, m
  bool last_lit_kept = false;  ///< the last frame with observations is in the window 4 frames later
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
  efio::backend::SlidingWindowParams params;
  params.estimate_latency = {setup.estimate_latency, setup.estimate_latency};
  params.latency_gain = setup.latency_gain;
  params.min_latency = setup.min_latency;
  efio::backend::CeresSlidingWindow window(rig, params);
  const efio::Duration period = efio::milliseconds(40);
  efio::imu::NavState dead_reckoning;  // IMU alone, from the same start
  Outcome out;
  std::optional<efio::imu::NavState> last;
  std::optional<std::size_t> last_lit;  // the last frame with observations, once it is dark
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
    const bool dark = t >= efio::secondsToNs(setup.dark_from);
    if (dark && !last_lit && k > 0) {
      last_lit = k - 1;
      if (setup.keep_last_lit) window.keepAsKeyframe(*last_lit);
    }
    window.addFrame(k, initial, pi, k % 4 == 0, hint);
    const efio::SE3 T_C_W = (truth.T_W_B * cam.T_B_C).inverse();
    const auto seen = [&](efio::Timestamp at, const Eigen::Vector3d& p_W) {
      return cam.camera.project((sim.trajectory().at(at).T_W_B * cam.T_B_C).inverse() * p_W);
    };
    for (std::size_t j = 0; setup.landmarks && !dark && j < points.size(); ++j) {
      const auto px = cam.camera.project(T_C_W * points[j]);
      if (!px || !cam.camera.isInside(*px, 4.0)) continue;
      if (setup.event_latency) {
        const efio::Timestamp then = t - efio::secondsToNs(*setup.event_latency);
        const efio::Duration dt = efio::milliseconds(5);
        const auto a = seen(then - dt, points[j]), b = seen(then, points[j]);
        if (!a || !b) continue;
        const Eigen::Vector2d velocity = (*b - *a) / efio::nsToSeconds(dt);
        window.addObservation(k, 0, j, *b + 0.5 * Eigen::Vector2d(n(rng), n(rng)), velocity);
      } else {
        window.addObservation(k, 1, j, *px + 0.5 * Eigen::Vector2d(n(rng), n(rng)));
      }
      if (!window.landmark(j)) window.setLandmark(j, points[j] + 0.03 * Eigen::Vector3d(n(rng), n(rng), n(rng)));
    }
    const auto summary = window.optimize();
    REQUIRE(summary.usable);
    last = window.state(k);
    REQUIRE(last);
    const double error = (last->T_W_B.translation() - truth.T_W_B.translation()).norm();
    out.worst_window = std::max(out.worst_window, error);
    if (t >= efio::milliseconds(2400)) out.worst_late = std::max(out.worst_late, error);
    if (dark) out.worst_dark = std::max(out.worst_dark, error);
    if (last_lit && k == *last_lit + 4) {
      const auto ids = window.frameIds();
      out.last_lit_kept = std::find(ids.begin(), ids.end(), *last_lit) != ids.end();
    }
    out.worst_imu = std::max(out.worst_imu, (dead_reckoning.T_W_B.translation() - truth.T_W_B.translation()).norm());
  }
  out.frames_in_window = window.frameIds().size();
  out.latency = window.latency(0);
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

TEST_CASE("the window estimates the event tracks' latency along their image velocity", "[backend][sim]") {
  // With the default gain the estimate converges within the 3 s; with a faster one it
  // converges early enough to show in the position error (the error of the first second,
  // before it has converged, stays in the estimate).
  Setup s;
  s.event_latency = 0.004;
  const Outcome o = runWindow(s);
  s.latency_gain = 0.3;
  const Outcome fast = runWindow(s);
  s.estimate_latency = false;
  const Outcome fixed = runWindow(s);
  s.estimate_latency = true;
  s.event_latency = 0.0;
  const Outcome none = runWindow(s);
  INFO("4 ms latency: estimated " << o.latency * 1e3 << " ms (gain 0.3: " << fast.latency * 1e3
                                  << " ms), worst error in the last 0.5 s " << fast.worst_late << " m (not estimated: "
                                  << fixed.worst_late << " m); no latency: estimated " << none.latency * 1e3
                                  << " ms, worst error in the last 0.5 s " << none.worst_late << " m");
  CHECK(std::abs(o.latency - 0.004) < 0.0005);
  CHECK(std::abs(fast.latency - 0.004) < 0.0005);
  CHECK(std::abs(none.latency) < 0.0006);
  CHECK(fixed.latency == 0.0);
  CHECK(fast.worst_late < 0.5 * fixed.worst_late);
  CHECK(fast.worst_late < 0.025);
  CHECK(none.worst_late < 0.02);
}

TEST_CASE("the estimated latency stays within its bounds", "[backend][sim]") {
  // Event tracks that lead by 4 ms (no event frame does): held at the default lower
  // bound, zero; estimated when the bound allows it.
  Setup s;
  s.event_latency = -0.004;
  s.latency_gain = 0.3;
  const Outcome bounded = runWindow(s);
  s.min_latency = -0.01;
  const Outcome free = runWindow(s);
  INFO("4 ms lead: " << bounded.latency * 1e3 << " ms with the default bound, " << free.latency * 1e3 << " ms with -10 ms");
  CHECK(bounded.latency == 0.0);
  CHECK(std::abs(free.latency + 0.004) < 0.0005);

  efio::backend::SlidingWindowParams p;
  p.min_latency = 0.02;
  CHECK_THROWS_WITH(efio::backend::CeresSlidingWindow(efio::sim::SimParams{}.rig, p),
                    "backend: min_latency must not exceed max_latency");
}

TEST_CASE("the last frame to see the scene before the lights go out stays as a keyframe", "[backend][sim]") {
  // Observations end at 1.66 s, after frame 33 (not a keyframe: those are every 4th). As a
  // non-keyframe it leaves the window three frames later with its observations; kept, it
  // stays with them until it is the oldest of the M keyframes. (The worst error in the
  // dark that follows is the same either way here, 4-5 cm after 1.2 s of IMU alone: over
  // six onsets from 1.34 to 2.14 s, 4.9 cm kept against 4.7 cm dropped, on average.)
  Setup s;
  s.dark_from = 1.66;
  const Outcome dropped = runWindow(s);
  s.keep_last_lit = true;
  const Outcome kept = runWindow(s);
  INFO("worst error in the dark: last lit frame kept " << kept.worst_dark << " m, dropped " << dropped.worst_dark << " m");
  CHECK(kept.last_lit_kept);
  CHECK_FALSE(dropped.last_lit_kept);
  CHECK(kept.worst_dark < 0.1);
  CHECK(dropped.worst_dark < 0.1);
}
