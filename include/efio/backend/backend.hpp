#pragma once
// The Backend policy: what the estimator needs from the optimiser of the sliding window.
// CeresSlidingWindow (sliding_window.hpp) is the shipped one.
#include <array>
#include <concepts>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "efio/camera/rig.hpp"
#include "efio/imu/preintegration.hpp"
#include "efio/imu/propagation.hpp"

namespace efio::backend {

/// What one optimisation did.
struct OptimizationReport {
  bool usable = false;          ///< the solution may be used (converged or stopped early)
  int iterations = 0;
  double final_cost = 0.0;
  std::size_t reprojections = 0;  ///< visual residuals in the problem
  /// Per sensor (0 events, 1 frames), after the optimisation: the visual residuals in the
  /// problem, those rejected as outliers, and the RMS reprojection error of the kept ones (px).
  std::array<std::size_t, 2> residuals{}, outliers{};
  std::array<double, 2> rms_px{};
  /// Per sensor, the kept residuals that observe the newest frame: what it saw itself.
  std::array<std::size_t, 2> newest{};
  /// The newest IMU factor's squared whitened residual after the optimisation (15 degrees
  /// of freedom: about 15 when the IMU and the rest agree); negative without one.
  double imu_chi2 = -1.0;
  /// Per sensor, its latency as the backend estimates it after this optimisation (s; 0
  /// when it does not).
  std::array<double, 2> latency{};
};

/// What the estimator knows of the sensor's motion at a frame, beyond the IMU.
struct MotionHint {
  /// Not moving (the paper's no-motion detector): a strong zero-velocity prior.
  bool still = false;
  /// Barely moving (the tracks showed no parallax over the last frames, as when hovering):
  /// the body stays near this position, W. A robust prior that gives way when the rest of
  /// the problem disagrees (a slow motion mistaken for a hover).
  std::optional<Eigen::Vector3d> hold;
};

template <class B>
concept Backend = requires(B b, const B cb, std::size_t frame, const imu::NavState& state,
                           std::optional<imu::Preintegration> imu, bool flag, const MotionHint& hint, int sensor, std::uint64_t landmark,
                           const Eigen::Vector2d& px, const Eigen::Vector3d& p_W) {
  typename B::Params;
  requires std::constructible_from<B, const camera::Rig&, typename B::Params>;
  b.addFrame(frame, state, imu, flag, hint);
  b.addObservation(frame, sensor, landmark, px);
  b.setLandmark(landmark, p_W);
  { cb.hasLandmark(landmark) } -> std::same_as<bool>;
  { b.optimize() } -> std::same_as<OptimizationReport>;
  { cb.state(frame) } -> std::same_as<std::optional<imu::NavState>>;
  { cb.landmarks() } -> std::same_as<std::vector<std::pair<std::uint64_t, Eigen::Vector3d>>>;
  { cb.frameIds() } -> std::same_as<std::vector<std::size_t>>;
};

}  // namespace efio::backend
