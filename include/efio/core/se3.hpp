#pragma once
// SE(3): rigid transforms T_A_B (maps points of frame B into frame A). Tangent vectors are
// ordered [ρ (translation part); φ (rotation vector)], as in Sophus.
#include <Eigen/Core>

#include "efio/core/so3.hpp"

namespace efio {

using Vector6d = Eigen::Matrix<double, 6, 1>;

/// A rigid transform: rotation R and translation t, p_A = R p_B + t.
class SE3 {
 public:
  SE3() = default;
  SE3(const SO3& R, const Eigen::Vector3d& t) : R_(R), t_(t) {}
  SE3(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) : R_(q), t_(t) {}
  explicit SE3(const Eigen::Matrix4d& T) : R_(Eigen::Matrix3d(T.topLeftCorner<3, 3>())), t_(T.topRightCorner<3, 1>()) {}

  static SE3 identity() { return SE3(); }

  static SE3 exp(const Vector6d& xi) {
    const Eigen::Vector3d rho = xi.head<3>();
    const Eigen::Vector3d phi = xi.tail<3>();
    return SE3(SO3::exp(phi), leftJacobian(phi) * rho);
  }
  Vector6d log() const {
    const Eigen::Vector3d phi = R_.log();
    Vector6d xi;
    xi << leftJacobianInverse(phi) * t_, phi;
    return xi;
  }

  SE3 inverse() const {
    const SO3 Rinv = R_.inverse();
    return SE3(Rinv, -(Rinv * t_));
  }
  SE3 operator*(const SE3& o) const { return SE3(R_ * o.R_, R_ * o.t_ + t_); }
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return R_ * p + t_; }

  const SO3& so3() const { return R_; }
  const Eigen::Vector3d& translation() const { return t_; }
  Eigen::Matrix3d rotationMatrix() const { return R_.matrix(); }
  const Eigen::Quaterniond& quaternion() const { return R_.quaternion(); }
  Eigen::Matrix4d matrix() const {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = R_.matrix();
    T.topRightCorner<3, 1>() = t_;
    return T;
  }
  /// Adjoint: T Exp(ξ) T⁻¹ = Exp(Ad(T) ξ).
  Eigen::Matrix<double, 6, 6> adjoint() const {
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
    const Eigen::Matrix3d R = R_.matrix();
    A.topLeftCorner<3, 3>() = R;
    A.topRightCorner<3, 3>() = hat(t_) * R;
    A.bottomRightCorner<3, 3>() = R;
    return A;
  }

 private:
  SO3 R_;
  Eigen::Vector3d t_ = Eigen::Vector3d::Zero();
};

/// Geodesic interpolation a·Exp(s·Log(a⁻¹b)); s = 0 gives a, s = 1 gives b.
inline SE3 interpolate(const SE3& a, const SE3& b, double s) {
  return a * SE3::exp(s * (a.inverse() * b).log());
}
/// Rotation interpolation a·Exp(s·Log(a⁻¹b)).
inline SO3 interpolate(const SO3& a, const SO3& b, double s) {
  return a * SO3::exp(s * (a.inverse() * b).log());
}

}  // namespace efio
