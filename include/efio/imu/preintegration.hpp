#pragma once
// On-manifold IMU preintegration (Forster et al., TRO 2017) with midpoint integration.
//
// Between frames i and j, with biases b fixed at their linearisation point:
//   ΔR_ij, Δv_ij, Δp_ij   such that  R_j = R_i ΔR_ij,
//                                    v_j = v_i + g Δt + R_i Δv_ij,
//                                    p_j = p_i + v_i Δt + ½ g Δt² + R_i Δp_ij.
// One step from sample k to k+1 (dt, midpoint rates, biases removed):
//   ω = ½(ω_k + ω_{k+1}) − b_g,  δR = Exp(ω dt),
//   ā = ½(ΔR (a_k − b_a) + ΔR δR (a_{k+1} − b_a)),
//   Δp += Δv dt + ½ ā dt²,  Δv += ā dt,  ΔR ← ΔR δR.
// The error state is [δφ, δv, δp] with ΔR_true = ΔR Exp(δφ). Its first-order recursion
// (exact for this discrete scheme) propagates both the 9×9 covariance and the 9×6
// Jacobian with respect to the biases [b_g, b_a].
#include <span>
#include <vector>

#include <Eigen/Core>

#include "efio/core/error.hpp"
#include "efio/core/imu_sample.hpp"
#include "efio/core/so3.hpp"
#include "efio/imu/noise.hpp"

namespace efio::imu {

using Matrix9d = Eigen::Matrix<double, 9, 9>;
using Matrix96d = Eigen::Matrix<double, 9, 6>;

class Preintegration {
 public:
  /// Indices of the error state.
  static constexpr int kRot = 0, kVel = 3, kPos = 6;
  /// Columns of the bias Jacobian.
  static constexpr int kGyroBias = 0, kAccBias = 3;

  Preintegration(const camera::ImuNoise& noise, const Bias& bias) : noise_(noise), bias_(bias) {}

  /// Preintegrates the samples, which must cover [t_i, t_j] exactly (the first sample at
  /// t_i, the last at t_j; the synchronizer interpolates the boundary samples).
  Preintegration(const camera::ImuNoise& noise, const Bias& bias, std::span<const ImuSample> samples)
      : Preintegration(noise, bias) {
    for (std::size_t k = 0; k + 1 < samples.size(); ++k) integrate(samples[k], samples[k + 1]);
  }

  /// Adds the interval between two consecutive samples.
  void integrate(const ImuSample& s0, const ImuSample& s1) {
    const Duration dt_ns = s1.t - s0.t;
    if (dt_ns < 0) throw DataError("Preintegration: IMU samples out of time order");
    if (samples_.empty() || samples_.back().t != s0.t) samples_.push_back(s0);
    samples_.push_back(s1);
    step(s0, s1, nsToSeconds(dt_ns));
    dt_ += dt_ns;
  }

  const Bias& bias() const { return bias_; }
  Duration dt() const { return dt_; }
  double dtSeconds() const { return nsToSeconds(dt_); }
  const SO3& deltaR() const { return dR_; }
  const Eigen::Vector3d& deltaV() const { return dv_; }
  const Eigen::Vector3d& deltaP() const { return dp_; }
  /// Covariance of [δφ, δv, δp] from the white measurement noise.
  const Matrix9d& covariance() const { return cov_; }
  /// d[δφ, δv, δp] / d[b_g, b_a] at the linearisation bias.
  const Matrix96d& biasJacobian() const { return J_bias_; }
  const std::vector<ImuSample>& samples() const { return samples_; }

  /// First-order bias correction to a new bias estimate.
  SO3 deltaR(const Bias& b) const {
    return dR_ * SO3::exp(J_bias_.block<3, 3>(kRot, kGyroBias) * (b.gyro - bias_.gyro));
  }
  Eigen::Vector3d deltaV(const Bias& b) const {
    return dv_ + J_bias_.block<3, 3>(kVel, kGyroBias) * (b.gyro - bias_.gyro) +
           J_bias_.block<3, 3>(kVel, kAccBias) * (b.acc - bias_.acc);
  }
  Eigen::Vector3d deltaP(const Bias& b) const {
    return dp_ + J_bias_.block<3, 3>(kPos, kGyroBias) * (b.gyro - bias_.gyro) +
           J_bias_.block<3, 3>(kPos, kAccBias) * (b.acc - bias_.acc);
  }

  /// Integrates the stored samples again at a new linearisation bias.
  void reintegrate(const Bias& b) {
    Preintegration fresh(noise_, b, samples_);
    *this = std::move(fresh);
  }

  /// Re-integrates when the bias moved further than the thresholds from the linearisation
  /// point (first-order correction is then no longer accurate). Returns true if it did.
  bool updateBias(const Bias& b, double gyro_threshold = 0.01, double acc_threshold = 0.1) {
    if ((b.gyro - bias_.gyro).norm() <= gyro_threshold && (b.acc - bias_.acc).norm() <= acc_threshold) return false;
    reintegrate(b);
    return true;
  }

 private:
  void step(const ImuSample& s0, const ImuSample& s1, double dt) {
    const Eigen::Vector3d w = 0.5 * (s0.gyro + s1.gyro) - bias_.gyro;
    const Eigen::Vector3d a0 = s0.acc - bias_.acc;
    const Eigen::Vector3d a1 = s1.acc - bias_.acc;
    const Eigen::Vector3d wdt = w * dt;
    const SO3 dR_step = SO3::exp(wdt);
    const Eigen::Matrix3d R0 = dR_.matrix();
    const SO3 R1_so3 = dR_ * dR_step;
    const Eigen::Matrix3d R1 = R1_so3.matrix();
    const Eigen::Matrix3d dR_stepT = dR_step.matrix().transpose();
    const Eigen::Matrix3d Jr = rightJacobian(wdt);
    const Eigen::Vector3d a_mid = 0.5 * (R0 * a0 + R1 * a1);

    // Error-state transition A and bias input B of this step.
    Matrix9d A = Matrix9d::Identity();
    A.block<3, 3>(kRot, kRot) = dR_stepT;
    const Eigen::Matrix3d dv_dphi = -0.5 * dt * (R0 * hat(a0) + R1 * hat(a1) * dR_stepT);
    A.block<3, 3>(kVel, kRot) = dv_dphi;
    A.block<3, 3>(kPos, kRot) = 0.5 * dt * dv_dphi;
    A.block<3, 3>(kPos, kVel) = dt * Eigen::Matrix3d::Identity();

    Matrix96d B = Matrix96d::Zero();
    B.block<3, 3>(kRot, kGyroBias) = -Jr * dt;
    const Eigen::Matrix3d dv_dbg = 0.5 * dt * dt * R1 * hat(a1) * Jr;
    B.block<3, 3>(kVel, kGyroBias) = dv_dbg;
    B.block<3, 3>(kPos, kGyroBias) = 0.5 * dt * dv_dbg;
    const Eigen::Matrix3d dv_dba = -0.5 * dt * (R0 + R1);
    B.block<3, 3>(kVel, kAccBias) = dv_dba;
    B.block<3, 3>(kPos, kAccBias) = 0.5 * dt * dv_dba;

    // White measurement noise enters like a bias of this step only, with the discrete
    // variance σ²/dt of the averaged rate.
    if (dt > 0.0) {
      const double qg = noise_.gyro_noise_density * noise_.gyro_noise_density / dt;
      const double qa = noise_.acc_noise_density * noise_.acc_noise_density / dt;
      const auto Bg = B.middleCols<3>(kGyroBias);
      const auto Ba = B.middleCols<3>(kAccBias);
      cov_ = A * cov_ * A.transpose() + qg * Bg * Bg.transpose() + qa * Ba * Ba.transpose();
    }
    J_bias_ = A * J_bias_ + B;

    dp_ += dv_ * dt + 0.5 * a_mid * dt * dt;
    dv_ += a_mid * dt;
    dR_ = R1_so3;
  }

  camera::ImuNoise noise_;
  Bias bias_;
  Duration dt_ = 0;
  SO3 dR_;
  Eigen::Vector3d dv_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d dp_ = Eigen::Vector3d::Zero();
  Matrix9d cov_ = Matrix9d::Zero();
  Matrix96d J_bias_ = Matrix96d::Zero();
  std::vector<ImuSample> samples_;
};

}  // namespace efio::imu
