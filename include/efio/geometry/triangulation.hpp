#pragma once
// Linear triangulation of a point from bearings in several posed cameras (the midpoint
// method in least squares: the point closest to every ray), with the checks that make a
// landmark trustworthy: positive depth, reprojection error, and conditioning (parallax).
#include <cmath>
#include <span>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "efio/core/se3.hpp"

namespace efio::geometry {

struct RayObservation {
  SE3 T_W_C;                ///< the camera pose
  Eigen::Vector3d bearing;  ///< direction of the ray in the camera frame (any norm)
};

struct TriangulationParams {
  double min_conditioning = 1e-3;  ///< smallest/largest eigenvalue of Σ(I − b bᵀ): ~ parallax²
  double max_angular_error = 2e-3; ///< rad, per ray (≈ 0.4 px at f = 200)
  double min_depth = 0.05;         ///< m, in every camera
};

enum class TriangulationStatus { Ok, TooFewRays, PoorlyConditioned, BehindCamera, LargeError };

struct Triangulation {
  TriangulationStatus status = TriangulationStatus::TooFewRays;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  double conditioning = 0.0;
  double max_angular_error = 0.0;
  bool ok() const { return status == TriangulationStatus::Ok; }
};

inline Triangulation triangulate(std::span<const RayObservation> rays, const TriangulationParams& p = {}) {
  Triangulation t;
  if (rays.size() < 2) return t;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (const auto& r : rays) {
    const Eigen::Vector3d b = (r.T_W_C.so3() * r.bearing).normalized();  // in W
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - b * b.transpose();
    A += P;
    rhs += P * r.T_W_C.translation();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
  t.conditioning = eig.eigenvalues()(0) / eig.eigenvalues()(2);
  if (!(t.conditioning >= p.min_conditioning)) {
    t.status = TriangulationStatus::PoorlyConditioned;
    return t;
  }
  t.p_W = A.ldlt().solve(rhs);
  for (const auto& r : rays) {
    const Eigen::Vector3d p_C = r.T_W_C.inverse() * t.p_W;
    if (!(p_C.z() > p.min_depth)) {
      t.status = TriangulationStatus::BehindCamera;
      return t;
    }
    const double err = std::acos(std::clamp(p_C.normalized().dot(r.bearing.normalized()), -1.0, 1.0));
    t.max_angular_error = std::max(t.max_angular_error, err);
  }
  t.status = t.max_angular_error <= p.max_angular_error ? TriangulationStatus::Ok : TriangulationStatus::LargeError;
  return t;
}

}  // namespace efio::geometry
