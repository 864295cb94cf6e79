#pragma once
// Analytic motions and their exact IMU samples, for the IMU tests.
#include <functional>
#include <random>
#include <vector>

#include "efio/core/imu_sample.hpp"
#include "efio/core/se3.hpp"
#include "efio/imu/noise.hpp"

namespace efio::test {

/// A body moving on a circle of radius r in the horizontal plane at rate w, facing along
/// the tangent, with a slow roll oscillation: a 6-DoF motion whose IMU readings are known
/// in closed form.
struct CircleMotion {
  double r = 1.5, w = 0.8, roll_amp = 0.3, roll_rate = 2.0;

  SO3 rotation(double t) const {
    return SO3::exp(Eigen::Vector3d(0, 0, w * t)) * SO3::exp(Eigen::Vector3d(roll_amp * std::sin(roll_rate * t), 0, 0));
  }
  Eigen::Vector3d position(double t) const { return {r * std::cos(w * t), r * std::sin(w * t), 0.2 * t}; }
  Eigen::Vector3d velocity(double t) const { return {-r * w * std::sin(w * t), r * w * std::cos(w * t), 0.2}; }
  Eigen::Vector3d acceleration(double t) const { return {-r * w * w * std::cos(w * t), -r * w * w * std::sin(w * t), 0}; }
  /// Body angular rate: R = Rz(wt) Rx(φ(t)) gives ω_B = Rx(φ)ᵀ (0, 0, w) + (φ', 0, 0).
  Eigen::Vector3d angularRate(double t) const {
    const double phi = roll_amp * std::sin(roll_rate * t);
    const double dphi = roll_amp * roll_rate * std::cos(roll_rate * t);
    return SO3::exp(Eigen::Vector3d(phi, 0, 0)).inverse() * Eigen::Vector3d(0, 0, w) + Eigen::Vector3d(dphi, 0, 0);
  }
  ImuSample sample(double t) const {
    ImuSample s;
    s.t = secondsToNs(t);
    s.acc = rotation(t).inverse() * (acceleration(t) - imu::gravityWorld());
    s.gyro = angularRate(t);
    return s;
  }
  std::vector<ImuSample> samples(double t0, double t1, double rate_hz = 1000.0) const {
    std::vector<ImuSample> out;
    const int n = static_cast<int>(std::lround((t1 - t0) * rate_hz));
    for (int k = 0; k <= n; ++k) out.push_back(sample(t0 + k / rate_hz));
    return out;
  }
};

}  // namespace efio::test
