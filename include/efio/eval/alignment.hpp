#pragma once
// Aligning an estimated trajectory to ground truth (Umeyama 1991, as
// rpg_trajectory_evaluation): SE(3) (rotation + translation, what a VIO is judged with:
// gravity makes scale, roll and pitch observable), Sim(3) (also a scale, for monocular
// visual odometry), and position + yaw (the 4 unobservable directions of VIO).
#include <stdexcept>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SVD>

#include "efio/core/error.hpp"
#include "efio/core/se3.hpp"

namespace efio::eval {

enum class Alignment { SE3, Sim3, PosYaw, None };

/// p_gt ≈ scale · R · p_est + t.
struct SimilarityTransform {
  double scale = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return scale * R * p + t; }
  SE3 apply(const SE3& T) const { return SE3(SO3(Eigen::Quaterniond(R)) * T.so3(), apply(T.translation())); }
};

/// The transform that best maps `est` onto `gt` (same length, paired) in least squares.
inline SimilarityTransform align(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& gt,
                                 Alignment kind) {
  SimilarityTransform out;
  if (kind == Alignment::None) return out;
  if (est.size() != gt.size()) throw DataError("align: the trajectories are not paired");
  const std::size_t need = kind == Alignment::PosYaw ? 1 : 3;
  if (est.size() < need) throw DataError("align: too few poses in the alignment span (" + std::to_string(est.size()) + ")");
  const double n = static_cast<double>(est.size());
  Eigen::Vector3d me = Eigen::Vector3d::Zero(), mg = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < est.size(); ++i) {
    me += est[i] / n;
    mg += gt[i] / n;
  }
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();  // cross-covariance gt·estᵀ
  double var_e = 0;
  for (std::size_t i = 0; i < est.size(); ++i) {
    C += (gt[i] - mg) * (est[i] - me).transpose() / n;
    var_e += (est[i] - me).squaredNorm() / n;
  }
  if (kind == Alignment::PosYaw) {
    // The rotation about z maximising Σ (R e)·g over the horizontal components.
    const double yaw = std::atan2(C(1, 0) - C(0, 1), C(0, 0) + C(1, 1));
    out.R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  } else {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
    if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;  // a rotation, not a reflection
    out.R = svd.matrixU() * S * svd.matrixV().transpose();
    if (kind == Alignment::Sim3) {
      if (var_e <= 0) throw DataError("align: the estimate does not move in the alignment span (no scale)");
      out.scale = (svd.singularValues().asDiagonal() * S).trace() / var_e;
    }
  }
  out.t = mg - out.scale * out.R * me;
  return out;
}

}  // namespace efio::eval
