#pragma once
// Analytic, C∞-smooth body trajectories for the simulator: a still start, then a sum of
// sinusoids whose amplitude grows over the sequence (as the ECD recordings speed up).
// Position and rotation vector are evaluated with their first two time derivatives
// exactly (forward-mode differentiation), so the IMU samples are exact derivatives.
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
};

inline MotionKind motionFromString(const std::string& s) {
  if (s == "6dof") return MotionKind::SixDof;
  if (s == "translation") return MotionKind::TranslationOnly;
  if (s == "hover") return MotionKind::Hover;
  throw ConfigError("unknown motion '" + s + "' (6dof, translation or hover)");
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
    for (int axis = 0; axis < 6; ++axis)
      for (int k = 0; k < kTerms; ++k) {
        const double f = base[(axis + 2 * k) % 6] * p.frequency_scale * (p.kind == MotionKind::Hover ? 9.0 : 1.0);
        omega_[axis][k] = 2.0 * M_PI * f;
        phase_[axis][k] = 2.0 * M_PI * uniform();
        weight_[axis][k] = (k == 0 ? 0.6 : 0.4 / (kTerms - 1)) * (0.8 + 0.4 * uniform());
      }
  }

  const TrajectoryParams& params() const { return p_; }

  Kinematics at(Timestamp t_ns) const {
    const double t = nsToSeconds(t_ns);
    const Jet2 env = envelope(t);
    const double trans = p_.kind == MotionKind::Hover ? 0.002 : p_.translation_amplitude;
    const double rot = p_.kind == MotionKind::Hover ? 0.004 : (p_.kind == MotionKind::TranslationOnly ? 0.0 : p_.rotation_amplitude);
    Jet2 x[6];
    const double tau = t - p_.static_duration;
    for (int axis = 0; axis < 6; ++axis) {
      Jet2 sum;
      for (int k = 0; k < kTerms; ++k)
        sum = sum + weight_[axis][k] * sinusoid(omega_[axis][k], phase_[axis][k], tau);
      x[axis] = (axis < 3 ? trans : rot) * (env * sum);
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

  // 0 while still, a quintic smoothstep over ramp_duration, then a linear growth from
  // start_amplitude to 1 at the end of the sequence (all C²).
  Jet2 envelope(double t) const {
    const double tau = t - p_.static_duration;
    if (tau <= 0.0) return {};
    const double T = std::max(1e-3, p_.duration - p_.static_duration);
    const double a0 = p_.start_amplitude, slope = (1.0 - a0) / T;
    const Jet2 growth{a0 + slope * tau, slope, 0.0};
    if (tau >= p_.ramp_duration) return growth;
    const double r = p_.ramp_duration, s = tau / r;
    const Jet2 smooth{s * s * s * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) * (1 - s) / r,
                      60 * s * (1 - s) * (1 - 2 * s) / (r * r)};
    return smooth * growth;
  }

  SE3 start_;
  TrajectoryParams p_;
  double omega_[6][kTerms], phase_[6][kTerms], weight_[6][kTerms];
};

}  // namespace efio::sim
