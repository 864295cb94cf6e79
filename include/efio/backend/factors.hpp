#pragma once
// The residuals of the sliding-window cost (paper section III-A):
//   J = Σ_i Σ_k Σ_j e_r' W_r e_r + Σ_k e_s' W_s e_s
// with e_r the reprojection error of landmark j in frame k on sensor i and e_s the
// preintegrated IMU error between consecutive frames. Parameter blocks:
//   pose   [qx qy qz qw px py pz]  T_W_B (Eigen quaternion order), manifold poseManifold()
//   speed  [vx vy vz bgx bgy bgz bax bay baz]  v_W and the biases
//   point  [x y z]  a landmark in W
// Jacobians by automatic differentiation (exact), the reprojection's analytic, all checked
// against numerical differences on the manifold in tests/backend.
#include <ceres/autodiff_cost_function.h>
#include <ceres/jet.h>
#include <ceres/sized_cost_function.h>
#include <ceres/manifold.h>
#include <ceres/product_manifold.h>
#include <ceres/rotation.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "efio/camera/camera.hpp"
#include "efio/imu/preintegration.hpp"

namespace efio::backend {

using PoseManifold = ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::EuclideanManifold<3>>;

/// Writes T_W_B into a pose block, and back.
inline void toBlock(const SE3& T, double* block) {
  const auto& q = T.quaternion();
  block[0] = q.x();
  block[1] = q.y();
  block[2] = q.z();
  block[3] = q.w();
  for (int k = 0; k < 3; ++k) block[4 + k] = T.translation()[k];
}
inline SE3 fromBlock(const double* block) {
  return SE3(Eigen::Quaterniond(block[3], block[0], block[1], block[2]), Eigen::Vector3d(block[4], block[5], block[6]));
}

namespace detail {
// Rotation vector of a quaternion given in Eigen order, for Jets (ceres uses w first).
template <class T>
Eigen::Matrix<T, 3, 1> logQuaternion(const Eigen::Quaternion<T>& q) {
  const T wxyz[4] = {q.w(), q.x(), q.y(), q.z()};
  Eigen::Matrix<T, 3, 1> w;
  ceres::QuaternionToAngleAxis(wxyz, w.data());
  return w;
}
template <class T>
Eigen::Quaternion<T> expQuaternion(const Eigen::Matrix<T, 3, 1>& w) {
  T wxyz[4];
  ceres::AngleAxisToQuaternion(w.data(), wxyz);
  return Eigen::Quaternion<T>(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
}
}  // namespace detail

/// The preintegrated IMU error between frames i and j (Forster et al. 2017, eq. 45), with
/// first-order bias correction and the bias random walk: 15 residuals
/// [δφ, δv, δp, δb_g, δb_a], whitened by the square root of the information.
class ImuFactor {
 public:
  ImuFactor(const imu::Preintegration& pi, const camera::ImuNoise& noise, const Eigen::Vector3d& g_W)
      : dt_(pi.dtSeconds()), dR_(pi.deltaR().quaternion()), dv_(pi.deltaV()), dp_(pi.deltaP()), J_(pi.biasJacobian()),
        bias_(pi.bias()), g_(g_W) {
    Eigen::Matrix<double, 15, 15> cov = Eigen::Matrix<double, 15, 15>::Zero();
    cov.topLeftCorner<9, 9>() = pi.covariance();
    cov.block<3, 3>(9, 9).diagonal().setConstant(noise.gyro_random_walk * noise.gyro_random_walk * dt_);
    cov.block<3, 3>(12, 12).diagonal().setConstant(noise.acc_random_walk * noise.acc_random_walk * dt_);
    cov.diagonal().array() += 1e-12;  // keeps a near-zero interval invertible
    const Eigen::Matrix<double, 15, 15> info = cov.inverse();
    sqrt_info_ = info.llt().matrixU();
  }

  template <class T>
  bool operator()(const T* pose_i, const T* speed_i, const T* pose_j, const T* speed_j, T* residual) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const Eigen::Quaternion<T>> q_i(pose_i), q_j(pose_j);
    const Eigen::Map<const V3> p_i(pose_i + 4), p_j(pose_j + 4), v_i(speed_i), v_j(speed_j);
    const Eigen::Map<const V3> bg_i(speed_i + 3), ba_i(speed_i + 6), bg_j(speed_j + 3), ba_j(speed_j + 6);
    const V3 dbg = bg_i - bias_.gyro.cast<T>(), dba = ba_i - bias_.acc.cast<T>();
    const Eigen::Quaternion<T> dR = dR_.cast<T>() * detail::expQuaternion<T>(J_.block<3, 3>(0, 0).cast<T>() * dbg);
    const V3 dv = dv_.cast<T>() + J_.block<3, 3>(3, 0).cast<T>() * dbg + J_.block<3, 3>(3, 3).cast<T>() * dba;
    const V3 dp = dp_.cast<T>() + J_.block<3, 3>(6, 0).cast<T>() * dbg + J_.block<3, 3>(6, 3).cast<T>() * dba;
    const Eigen::Quaternion<T> q_i_inv = q_i.conjugate();
    const V3 g = g_.cast<T>();
    const T dt(dt_);
    Eigen::Matrix<T, 15, 1> r;
    r.template segment<3>(0) = detail::logQuaternion<T>(dR.conjugate() * q_i_inv * q_j);
    r.template segment<3>(3) = q_i_inv * (v_j - v_i - g * dt) - dv;
    r.template segment<3>(6) = q_i_inv * (p_j - p_i - v_i * dt - T(0.5) * g * dt * dt) - dp;
    r.template segment<3>(9) = bg_j - bg_i;
    r.template segment<3>(12) = ba_j - ba_i;
    Eigen::Map<Eigen::Matrix<T, 15, 1>> out(residual);
    out = sqrt_info_.cast<T>() * r;
    return true;
  }

  static ceres::CostFunction* create(const imu::Preintegration& pi, const camera::ImuNoise& noise,
                                     const Eigen::Vector3d& g_W) {
    return new ceres::AutoDiffCostFunction<ImuFactor, 15, 7, 9, 7, 9>(new ImuFactor(pi, noise, g_W));
  }

 private:
  double dt_;
  Eigen::Quaterniond dR_;
  Eigen::Vector3d dv_, dp_;
  imu::Matrix96d J_;
  imu::Bias bias_;
  Eigen::Vector3d g_;
  Eigen::Matrix<double, 15, 15> sqrt_info_;
};

/// The velocity of a still frame is zero: 3 residuals v / σ (speed block).
struct ZeroVelocityPrior {
  double inv_sigma;
  template <class T>
  bool operator()(const T* speed, T* r) const {
    for (int k = 0; k < 3; ++k) r[k] = speed[k] * T(inv_sigma);
    return true;
  }
};

/// A held position (a hover): (p − p_hold) / σ (pose block).
struct HoldPositionPrior {
  Eigen::Vector3d p;
  double inv_sigma;
  template <class T>
  bool operator()(const T* pose, T* r) const {
    for (int k = 0; k < 3; ++k) r[k] = (pose[4 + k] - T(p[k])) * T(inv_sigma);
    return true;
  }
};

/// The first frame's biases: (b − b0) / σ (speed block).
struct BiasPrior {
  Eigen::Matrix<double, 6, 1> b0, inv_sigma;
  template <class T>
  bool operator()(const T* speed, T* r) const {
    for (int k = 0; k < 6; ++k) r[k] = (speed[3 + k] - T(b0[k])) * T(inv_sigma[k]);
    return true;
  }
};

/// The gauge: the first pose's position and yaw, (t − t0, yaw(q q0⁻¹)) / σ, with the yaw
/// the z component of the rotation vector (W has z up).
struct GaugePrior {
  Eigen::Quaterniond q0;
  Eigen::Vector3d t0;
  double inv_sigma;
  template <class T>
  bool operator()(const T* pose, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(pose);
    const Eigen::Matrix<T, 3, 1> w = detail::logQuaternion<T>(q * q0.cast<T>().conjugate());
    for (int k = 0; k < 3; ++k) r[k] = (pose[4 + k] - T(t0[k])) * T(inv_sigma);
    r[3] = w[2] * T(inv_sigma);
    return true;
  }
};

/// The reprojection error of a landmark in one camera of the rig: z − π(T_C_B T_B_W p_W),
/// whitened by 1/σ (pixels), per sensor. The most numerous residual, so its Jacobians are
/// analytic (automatic differentiation made it most of the backend's time): with the
/// left perturbation R_W_B ← exp(δ) R_W_B,
///   ∂p_B/∂δ = R_W_Bᵀ [p_W − t_W_B]×,  ∂p_B/∂t_W_B = −R_W_Bᵀ,  ∂p_B/∂p_W = R_W_Bᵀ,
/// and the distortion's 2×2 Jacobian by dual numbers. Ceres's quaternion manifold
/// perturbs on the left too, by the rotation exp(2δ) (its quaternion is [cos|δ|,
/// sin|δ| δ/|δ|]), with a plus-Jacobian P (4×3) that is orthonormal at unit quaternions:
/// the ambient Jacobian 2 J_δ Pᵀ gives the tangent Jacobian 2 J_δ.
class ReprojectionFactor final : public ceres::SizedCostFunction<2, 7, 3> {
 public:
  ReprojectionFactor(const camera::Camera& camera, const SE3& T_B_C, const Eigen::Vector2d& observed, double sigma_px)
      : camera_(camera), R_C_B_(T_B_C.so3().inverse().matrix()), t_C_B_(T_B_C.inverse().translation()), z_(observed),
        inv_sigma_(1.0 / sigma_px) {}

  bool Evaluate(double const* const* parameters, double* residual, double** jacobians) const override {
    const double* pose = parameters[0];
    const Eigen::Quaterniond q_W_B(pose[3], pose[0], pose[1], pose[2]);
    const Eigen::Map<const Eigen::Vector3d> t_W_B(pose + 4), p_W(parameters[1]);
    const Eigen::Matrix3d R_B_W = q_W_B.toRotationMatrix().transpose();
    const Eigen::Vector3d d = p_W - t_W_B;
    const Eigen::Vector3d p_C = R_C_B_ * (R_B_W * d) + t_C_B_;
    // Behind the camera: a large constant residual, so the robust loss discards it.
    if (!(p_C.z() > 1e-6)) {
      residual[0] = residual[1] = 1e3;
      if (jacobians)
        for (int b = 0; b < 2; ++b)
          if (jacobians[b]) std::fill(jacobians[b], jacobians[b] + 2 * (b == 0 ? 7 : 3), 0.0);
      return true;
    }
    using Dual = ceres::Jet<double, 2>;
    Dual xd, yd;
    camera::distortPoint(camera_.distortion(), Dual(p_C.x() / p_C.z(), 0), Dual(p_C.y() / p_C.z(), 1), xd, yd);
    residual[0] = (z_.x() - (camera_.fx() * xd.a + camera_.cx())) * inv_sigma_;
    residual[1] = (z_.y() - (camera_.fy() * yd.a + camera_.cy())) * inv_sigma_;
    if (!jacobians) return true;
    // ∂r/∂p_C = −(1/σ) diag(f) D ∂(x/z, y/z)/∂p_C
    Eigen::Matrix2d D;
    D << camera_.fx() * xd.v[0], camera_.fx() * xd.v[1], camera_.fy() * yd.v[0], camera_.fy() * yd.v[1];
    const double iz = 1.0 / p_C.z();
    Eigen::Matrix<double, 2, 3> dn;
    dn << iz, 0, -p_C.x() * iz * iz, 0, iz, -p_C.y() * iz * iz;
    const Eigen::Matrix<double, 2, 3> dr_dpB = -inv_sigma_ * D * dn * R_C_B_;
    if (jacobians[0]) {
      Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(jacobians[0]);
      Eigen::Matrix3d skew;
      skew << 0, -d.z(), d.y(), d.z(), 0, -d.x(), -d.y(), d.x(), 0;
      const Eigen::Matrix<double, 2, 3> J_delta = dr_dpB * R_B_W * skew;
      Eigen::Matrix<double, 4, 3, Eigen::RowMajor> P;
      ceres::EigenQuaternionManifold().PlusJacobian(pose, P.data());
      J.leftCols<4>() = 2.0 * J_delta * P.transpose();
      J.rightCols<3>() = -dr_dpB * R_B_W;
    }
    if (jacobians[1]) {
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(jacobians[1]);
      J = dr_dpB * R_B_W;
    }
    return true;
  }

  static ceres::CostFunction* create(const camera::Camera& camera, const SE3& T_B_C, const Eigen::Vector2d& observed,
                                     double sigma_px) {
    return new ReprojectionFactor(camera, T_B_C, observed, sigma_px);
  }

 private:
  camera::Camera camera_;
  Eigen::Matrix3d R_C_B_;
  Eigen::Vector3d t_C_B_;
  Eigen::Vector2d z_;
  double inv_sigma_;
};

}  // namespace efio::backend
