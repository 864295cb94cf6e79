#pragma once
// SO(3) on Eigen: exp/log maps, composition, and the right/left Jacobians used by IMU
// preintegration. Tangent vectors are rotation vectors (axis × angle, rad).
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace efio {

/// The skew-symmetric matrix [w]x with [w]x v = w × v.
inline Eigen::Matrix3d hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d m;
  m << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return m;
}
/// Inverse of hat().
inline Eigen::Vector3d vee(const Eigen::Matrix3d& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

/// A rotation, stored as a unit quaternion.
class SO3 {
 public:
  SO3() = default;
  explicit SO3(const Eigen::Quaterniond& q) : q_(q.normalized()) {}
  explicit SO3(const Eigen::Matrix3d& R) : q_(Eigen::Quaterniond(R).normalized()) {}

  static SO3 identity() { return SO3(); }

  /// exp: rotation vector -> rotation.
  static SO3 exp(const Eigen::Vector3d& w) {
    const double theta2 = w.squaredNorm();
    const double theta = std::sqrt(theta2);
    double real, imag;  // q = [cos(θ/2), sin(θ/2)/θ · w]
    if (theta < 1e-8) {
      real = 1.0 - theta2 / 8.0;
      imag = 0.5 - theta2 / 48.0;
    } else {
      real = std::cos(0.5 * theta);
      imag = std::sin(0.5 * theta) / theta;
    }
    SO3 r;
    r.q_ = Eigen::Quaterniond(real, imag * w.x(), imag * w.y(), imag * w.z());
    return r;
  }

  /// log: rotation -> rotation vector with angle in [0, π]. Accurate near 0 and near π.
  Eigen::Vector3d log() const {
    Eigen::Vector3d v = q_.vec();
    double w = q_.w();
    if (w < 0.0) {  // the same rotation with angle <= π
      v = -v;
      w = -w;
    }
    const double n = v.norm();
    if (n < 1e-8) return (2.0 / w) * (1.0 - n * n / (3.0 * w * w)) * v;
    return (2.0 * std::atan2(n, w) / n) * v;
  }

  SO3 inverse() const {
    SO3 r;
    r.q_ = q_.conjugate();
    return r;
  }
  SO3 operator*(const SO3& o) const {
    SO3 r;
    r.q_ = (q_ * o.q_).normalized();
    return r;
  }
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return q_ * p; }

  Eigen::Matrix3d matrix() const { return q_.toRotationMatrix(); }
  const Eigen::Quaterniond& quaternion() const { return q_; }

 private:
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
};

namespace detail {
// Coefficients a = (1 - cos θ)/θ², b = (θ - sin θ)/θ³, with Taylor series near 0.
inline void so3JacobianCoefficients(double theta, double& a, double& b) {
  const double t2 = theta * theta;
  if (theta < 1e-4) {
    a = 0.5 - t2 / 24.0;
    b = 1.0 / 6.0 - t2 / 120.0;
  } else {
    a = (1.0 - std::cos(theta)) / t2;
    b = (theta - std::sin(theta)) / (t2 * theta);
  }
}
// c = 1/θ² − (1 + cos θ)/(2 θ sin θ), the quadratic coefficient of the inverse Jacobians.
inline double so3InverseJacobianCoefficient(double theta) {
  if (theta < 1e-4) return 1.0 / 12.0 + theta * theta / 720.0;
  return 1.0 / (theta * theta) - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
}
}  // namespace detail

/// Right Jacobian: Exp(w + δ) ≈ Exp(w) Exp(Jr(w) δ).
inline Eigen::Matrix3d rightJacobian(const Eigen::Vector3d& w) {
  double a, b;
  detail::so3JacobianCoefficients(w.norm(), a, b);
  const Eigen::Matrix3d W = hat(w);
  return Eigen::Matrix3d::Identity() - a * W + b * W * W;
}
/// Left Jacobian: Exp(w + δ) ≈ Exp(Jl(w) δ) Exp(w).
inline Eigen::Matrix3d leftJacobian(const Eigen::Vector3d& w) {
  double a, b;
  detail::so3JacobianCoefficients(w.norm(), a, b);
  const Eigen::Matrix3d W = hat(w);
  return Eigen::Matrix3d::Identity() + a * W + b * W * W;
}
/// Inverse of the right Jacobian: Log(Exp(w) Exp(δ)) ≈ w + Jr⁻¹(w) δ. Valid for |w| < 2π.
inline Eigen::Matrix3d rightJacobianInverse(const Eigen::Vector3d& w) {
  const Eigen::Matrix3d W = hat(w);
  return Eigen::Matrix3d::Identity() + 0.5 * W +
         detail::so3InverseJacobianCoefficient(w.norm()) * W * W;
}
/// Inverse of the left Jacobian: Log(Exp(δ) Exp(w)) ≈ w + Jl⁻¹(w) δ.
inline Eigen::Matrix3d leftJacobianInverse(const Eigen::Vector3d& w) {
  const Eigen::Matrix3d W = hat(w);
  return Eigen::Matrix3d::Identity() - 0.5 * W +
         detail::so3InverseJacobianCoefficient(w.norm()) * W * W;
}

}  // namespace efio
