#pragma once
// Propagation of the navigation state (T_W_B, v_W, biases) over IMU samples, directly or
// through a preintegrated measurement, and the body motion inside a time window for the
// event renderer.
#include <algorithm>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "efio/core/error.hpp"
#include "efio/core/imu_sample.hpp"
#include "efio/core/se3.hpp"
#include "efio/imu/noise.hpp"
#include "efio/imu/preintegration.hpp"

namespace efio::imu {

/// The state of the IMU body B in the world W at time t.
struct NavState {
  Timestamp t = 0;
  SE3 T_W_B;
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Bias bias;
};

/// Applies a preintegrated measurement to a state (Forster eq. 33, with bias correction).
inline NavState predict(const NavState& s, const Preintegration& pi, const Eigen::Vector3d& g_W = gravityWorld()) {
  const double dt = pi.dtSeconds();
  const SO3& R = s.T_W_B.so3();
  NavState out = s;
  out.t = s.t + pi.dt();
  const Eigen::Vector3d p = s.T_W_B.translation() + s.v_W * dt + 0.5 * g_W * dt * dt + R * pi.deltaP(s.bias);
  out.v_W = s.v_W + g_W * dt + R * pi.deltaV(s.bias);
  out.T_W_B = SE3(R * pi.deltaR(s.bias), p);
  return out;
}

/// One midpoint step of the state between two consecutive samples (no preintegration).
inline NavState propagateStep(const NavState& s, const ImuSample& s0, const ImuSample& s1,
                              const Eigen::Vector3d& g_W = gravityWorld()) {
  const double dt = nsToSeconds(s1.t - s0.t);
  const SO3& R0 = s.T_W_B.so3();
  const SO3 R1 = R0 * SO3::exp((0.5 * (s0.gyro + s1.gyro) - s.bias.gyro) * dt);
  const Eigen::Vector3d a_W = 0.5 * (R0 * (s0.acc - s.bias.acc) + R1 * (s1.acc - s.bias.acc)) + g_W;
  NavState out = s;
  out.t = s1.t;
  out.T_W_B = SE3(R1, s.T_W_B.translation() + s.v_W * dt + 0.5 * a_W * dt * dt);
  out.v_W = s.v_W + a_W * dt;
  return out;
}

/// Propagates a state over samples that start at the state's time (directly, no
/// preintegration). The result is at the last sample's time.
inline NavState propagate(const NavState& s, std::span<const ImuSample> samples,
                          const Eigen::Vector3d& g_W = gravityWorld()) {
  NavState out = s;
  for (std::size_t k = 0; k + 1 < samples.size(); ++k) out = propagateStep(out, samples[k], samples[k + 1], g_W);
  return out;
}

/// The body poses at every sample time of a window, for looking up the relative motion
/// T_{B(t0)}_{B(t)} at any t inside it (interpolated in SE(3) between samples).
class WindowMotion {
 public:
  WindowMotion() = default;

  /// Direct integration from `start` over samples starting at start.t.
  static WindowMotion integrate(const NavState& start, std::span<const ImuSample> samples,
                                const Eigen::Vector3d& g_W = gravityWorld()) {
    WindowMotion m;
    NavState s = start;
    m.add(s);
    for (std::size_t k = 0; k + 1 < samples.size(); ++k) m.add(s = propagateStep(s, samples[k], samples[k + 1], g_W));
    return m;
  }

  /// The same through preintegration from the window start to every sample.
  static WindowMotion preintegrate(const NavState& start, std::span<const ImuSample> samples,
                                   const camera::ImuNoise& noise, const Eigen::Vector3d& g_W = gravityWorld()) {
    WindowMotion m;
    m.add(start);
    Preintegration pi(noise, start.bias);
    for (std::size_t k = 0; k + 1 < samples.size(); ++k) {
      pi.integrate(samples[k], samples[k + 1]);
      m.add(predict(start, pi, g_W));
    }
    return m;
  }

  bool empty() const { return times_.empty(); }
  Timestamp begin() const { return times_.front(); }
  Timestamp end() const { return times_.back(); }
  const std::vector<SE3>& poses() const { return T_W_B_; }

  /// T_W_B at time t, interpolated; clamped to the window's ends.
  SE3 poseAt(Timestamp t) const {
    if (times_.empty()) throw DataError("WindowMotion: no samples");
    if (t <= times_.front()) return T_W_B_.front();
    if (t >= times_.back()) return T_W_B_.back();
    const auto it = std::upper_bound(times_.begin(), times_.end(), t);
    const std::size_t k = static_cast<std::size_t>(it - times_.begin());
    const double s = static_cast<double>(t - times_[k - 1]) / static_cast<double>(times_[k] - times_[k - 1]);
    return interpolate(T_W_B_[k - 1], T_W_B_[k], s);
  }

  /// T_{B(t_ref)}_{B(t)}: maps points of the body at t into the body at t_ref.
  SE3 relative(Timestamp t_ref, Timestamp t) const { return poseAt(t_ref).inverse() * poseAt(t); }

 private:
  void add(const NavState& s) {
    times_.push_back(s.t);
    T_W_B_.push_back(s.T_W_B);
  }
  std::vector<Timestamp> times_;
  std::vector<SE3> T_W_B_;
};

}  // namespace efio::imu
