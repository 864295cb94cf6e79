#pragma once
// Analytic, C∞-smooth body trajectories for the simulator: a still start, then a sum of
// sinusoids whose amplitude grows over the sequence (as the ECD recordings speed up).
// Position and rotation vector are evaluated with their first two time derivatives
// exactly (forward-mode differentiation), so the IMU samples are exact derivatives.
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include <Eigen/Core>

#include "efio/core/error.hpp"
#include "efio/core/se3.hpp"
#include "efio/core/time.hpp"

namespace efio::sim {

/// A value with its first and second time derivatives.
struct Jet2 {
  double v = 0, d = 0, dd = 0;
};
inline Jet2 operator+(Jet2 a, Jet2 b) { return {a.v + b.v, a.d + b.d, a.dd + b.dd}; }
inline Jet2 operator*(Jet2 a, Jet2 b) { return {a.v * b.v, a.d * b.v + a.v * b.d, a.dd * b.v + 2 * a.d * b.d + a.v * b.dd}; }
inline Jet2 operator*(double s, Jet2 a) { return {s * a.v, s * a.d, s * a.dd}; }
/// sin(ω t + φ) as a jet in t.
inline Jet2 sinusoid(double omega, double phase, double t) {
  const double s = std::sin(omega * t + phase), c = std::cos(omega * t + phase);
  return {s, omega * c, -omega * omega * s};
}

enum class MotionKind {
  SixDof,           ///< hand-held-like rotation and translation
  TranslationOnly,  ///< the same translation, constant orientation
  Hover,            ///< near still: small vibration
  /// Hovering (the vibration), then from `move_start` a slow hand-held motion of
  /// `move_amplitude` that grows in over a second: a hover that ends.
  HoverThenMove,
  /// Hovering while the body drifts slowly and steadily (`drift_speed`) in a direction
  /// drawn from the seed: never still, never a hover.
  SlowDrift,
};

inline MotionKind motionFromString(const std::string& s) {
  if (s == "6dof") return MotionKind::SixDof;
  if (s == "translation") return MotionKind::TranslationOnly;
  if (s == "hover") return MotionKind::Hover;
  if (s == "hover-move") return MotionKind::HoverThenMove;
  if (s == "drift") return MotionKind::SlowDrift;
  throw ConfigError("unknown motion '" + s + "' (6dof, translation, hover, hover-move or drift)");
}

struct TrajectoryParams {
  MotionKind kind = MotionKind::SixDof;
  double static_duration = 1.5;  ///< s, still at the start (static initialisation)
  double ramp_duration = 1.0;    ///< s, smooth start of the motion after it
  double duration = 15.0;        ///< s, whole sequence (the amplitude grows until the end)
  double translation_amplitude = 0.25;  ///< m, at the end of the sequence
  double rotation_amplitude = 0.35;     ///< rad, at the end of the sequence
  double start_amplitude = 0.35;        ///< fraction of the final amplitude when motion starts
  double frequency_scale = 1.0;         ///< scales every motion frequency
  /// The vibration of the hovering kinds (m, rad; at ~3-13 Hz).
  double hover_translation = 0.002, hover_rotation = 0.004;
  double move_start = 7.5;       ///< s, HoverThenMove: when the slow motion begins
  double move_amplitude = 0.05;  ///< m, HoverThenMove: of the slow motion (rotation: 2 rad/m of it)
  double drift_speed = 0.01;     ///< m/s, SlowDrift
  unsigned seed = 1;                    ///< phases of the sinusoids
};

/// The state of the body at one instant, with exact derivatives.
struct Kinematics {
  SE3 T_W_B;
  Eigen::Vector3d v_W;      ///< velocity
  Eigen::Vector3d a_W;      ///< acceleration
  Eigen::Vector3d omega_B;  ///< angular rate in the body frame
};

class Trajectory {
 public:
  /// `T_W_B0`: the pose at rest at the start.
  Trajectory(const SE3& T_W_B0, TrajectoryParams p) : start_(T_W_B0), p_(p) {
    // Incommensurate frequencies (Hz) per axis: hand-held motion has most energy at 0.3-1.5 Hz.
    const std::array<double, 6> base = {0.37, 0.53, 0.71, 0.91, 1.13, 1.41};
    std::uint64_t state = 0x9E3779B97F4A7C15ull * (p.seed + 1);
    auto uniform = [&] {
      state ^= state << 13;
      state ^= state >> 7;
      state ^= state << 17;
      return static_cast<double>(state >> 11) / 9007199254740992.0;
    };
    // Two sets of terms: the motion, and the vibration of a hover (9x faster).
    for (int set = 0; set < 2; ++set)
      for (int axis = 0; axis < 6; ++axis)
        for (int k = 0; k < kTerms; ++k) {
          const double f = base[(axis + 2 * k) % 6] * p.frequency_scale * (set == 1 ? 9.0 : 1.0);
          omega_[set][axis][k] = 2.0 * M_PI * f;
          phase_[set][axis][k] = 2.0 * M_PI * uniform();
          weight_[set][axis][k] = (k == 0 ? 0.6 : 0.4 / (kTerms - 1)) * (0.8 + 0.4 * uniform());
        }
    drift_direction_ = Eigen::Vector3d(uniform() - 0.5, uniform() - 0.5, 0.3 * (uniform() - 0.5)).normalized();
  }

  const TrajectoryParams& params() const { return p_; }

  Kinematics at(Timestamp t_ns) const {
    const double t = nsToSeconds(t_ns);
    const double tau = t - p_.static_duration;
    Jet2 x[6];
    const bool hovering = p_.kind == MotionKind::Hover || p_.kind == MotionKind::HoverThenMove || p_.kind == MotionKind::SlowDrift;
    if (hovering) {
      // The vibration at a constant amplitude once the ramp is done.
      const Jet2 env = ramp(tau, p_.ramp_duration);
      for (int axis = 0; axis < 6; ++axis)
        x[axis] = (axis < 3 ? p_.hover_translation : p_.hover_rotation) * (env * terms(1, axis, tau));
    }
    if (p_.kind == MotionKind::HoverThenMove) {
      // The slow motion: the hand-held terms at a constant, small amplitude.
      const double since = t - std::max(p_.move_start, p_.static_duration);
      const Jet2 env = ramp(since, 1.0);
      for (int axis = 0; axis < 6; ++axis)
        x[axis] = x[axis] + (axis < 3 ? p_.move_amplitude : 2.0 * p_.move_amplitude) * (env * terms(0, axis, since));
    } else if (p_.kind == MotionKind::SlowDrift) {
      // A constant velocity reached over a second: position = speed · (the ramp's integral).
      const double r = p_.ramp_duration;
      Jet2 travelled;
      if (tau > 0) {
        const double s = std::min(tau / r, 1.0);
        // ∫ smoothstep over [0, s] in units of r, then linear
        const double area = r * (s * s * s * s * (2.5 - 3 * s + s * s));
        const Jet2 env = ramp(tau, r);
        travelled = {area + std::max(0.0, tau - r), env.v, env.d};
      }
      for (int axis = 0; axis < 3; ++axis) x[axis] = x[axis] + (p_.drift_speed * drift_direction_[axis]) * travelled;
    } else if (!hovering) {
      const Jet2 env = envelope(t);
      const double trans = p_.translation_amplitude;
      const double rot = p_.kind == MotionKind::TranslationOnly ? 0.0 : p_.rotation_amplitude;
      for (int axis = 0; axis < 6; ++axis) x[axis] = (axis < 3 ? trans : rot) * (env * terms(0, axis, tau));
    }
    const Eigen::Vector3d p(x[0].v, x[1].v, x[2].v), dp(x[0].d, x[1].d, x[2].d), ddp(x[0].dd, x[1].dd, x[2].dd);
    const Eigen::Vector3d theta(x[3].v, x[4].v, x[5].v), dtheta(x[3].d, x[4].d, x[5].d);
    // R_W_B = R_0 Exp(θ) with θ in the start body frame: ω_B = Jr(θ) θ'.
    Kinematics k;
    k.T_W_B = SE3(start_.so3() * SO3::exp(theta), start_.translation() + p);
    k.v_W = dp;
    k.a_W = ddp;
    k.omega_B = rightJacobian(theta) * dtheta;
    return k;
  }

 private:
  static constexpr int kTerms = 3;

  // The sum of one set's sinusoids for one axis at time tau.
  Jet2 terms(int set, int axis, double tau) const {
    Jet2 sum;
    for (int k = 0; k < kTerms; ++k) sum = sum + weight_[set][axis][k] * sinusoid(omega_[set][axis][k], phase_[set][axis][k], tau);
    return sum;
  }

  // 0 before tau = 0, a quintic smoothstep over r, then 1 (C²).
  static Jet2 ramp(double tau, double r) {
    if (tau <= 0.0) return {};
    if (tau >= r) return {1.0, 0.0, 0.0};
    const double s = tau / r;
    return {s * s * s * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) * (1 - s) / r, 60 * s * (1 - s) * (1 - 2 * s) / (r * r)};
  }

  // 0 while still, the ramp, then a linear growth from start_amplitude to 1 at the end of
  // the sequence (all C²).
  Jet2 envelope(double t) const {
    const double tau = t - p_.static_duration;
    if (tau <= 0.0) return {};
    const double T = std::max(1e-3, p_.duration - p_.static_duration);
    const double a0 = p_.start_amplitude, slope = (1.0 - a0) / T;
    const Jet2 growth{a0 + slope * tau, slope, 0.0};
    return ramp(tau, p_.ramp_duration) * growth;
  }

  SE3 start_;
  TrajectoryParams p_;
  double omega_[2][6][kTerms], phase_[2][6][kTerms], weight_[2][6][kTerms];
  Eigen::Vector3d drift_direction_ = Eigen::Vector3d::UnitX();
};

}  // namespace efio::sim
