#pragma once
// The IMU noise model. The rig gives continuous-time densities (Kalibr convention); at a
// sample period dt the white noise of one sample has σ_d = σ_c / √dt and the bias random
// walk advances by σ_b,d = σ_b,c · √dt per sample.
#include <cmath>

#include <Eigen/Core>

#include "efio/camera/rig.hpp"

namespace efio::imu {

/// Standard gravity (m/s²). In W gravity points along −z: g_W = (0, 0, −kGravity).
inline constexpr double kGravity = 9.81;

inline Eigen::Vector3d gravityWorld(double magnitude = kGravity) { return {0.0, 0.0, -magnitude}; }

/// Per-sample standard deviations of the IMU noise at one sample period.
struct DiscreteNoise {
  double gyro_sigma = 0.0;       ///< rad/s, white noise of one gyro sample
  double acc_sigma = 0.0;        ///< m/s², white noise of one accelerometer sample
  double gyro_bias_sigma = 0.0;  ///< rad/s, gyro bias change per sample
  double acc_bias_sigma = 0.0;   ///< m/s², accelerometer bias change per sample
};

inline DiscreteNoise discretize(const camera::ImuNoise& n, double dt_seconds) {
  const double s = std::sqrt(dt_seconds);
  return {n.gyro_noise_density / s, n.acc_noise_density / s, n.gyro_random_walk * s, n.acc_random_walk * s};
}

/// Gyro and accelerometer biases.
struct Bias {
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();
};

}  // namespace efio::imu
