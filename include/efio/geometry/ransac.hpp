#pragma once
// Outlier rejection between two frames when the rotation is known (from the IMU): the
// epipolar constraint f2ᵀ [t]× R f1 = 0 is linear in the translation direction t,
// t · ((R f1) × f2) = 0, so two correspondences fix t (2-point RANSAC). Deterministic for a
// seed. Near-zero translation makes every correspondence consistent, as it should.
#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "efio/core/so3.hpp"

namespace efio::geometry {

struct RansacParams {
  double threshold = 6e-3;  ///< epipolar residual |t · ((R f1) × f2)| for unit vectors (≈ rad; 1.2 px at f = 200)
  int iterations = 100;
  std::uint64_t seed = 42;
};

/// Marks inliers (true) among correspondences f1 (frame 1) ↔ f2 (frame 2), with R = R_2_1.
/// Returns the inlier count.
inline std::size_t translationRansac(const SO3& R_2_1, std::span<const Eigen::Vector3d> f1, std::span<const Eigen::Vector3d> f2,
                                     std::vector<bool>& inlier, const RansacParams& p = {}) {
  const std::size_t n = f1.size();
  inlier.assign(n, true);
  if (n < 3) return n;
  std::vector<Eigen::Vector3d> normals(n);
  bool all_small = true;
  for (std::size_t i = 0; i < n; ++i) {
    normals[i] = (R_2_1 * f1[i].normalized()).cross(f2[i].normalized());
    all_small = all_small && normals[i].norm() < p.threshold;
  }
  if (all_small) return n;  // (near) pure rotation: nothing to reject
  std::mt19937_64 rng(p.seed);
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  std::vector<bool> best(n, false);
  std::size_t best_count = 0;
  for (int it = 0; it < p.iterations; ++it) {
    const std::size_t a = pick(rng), b = pick(rng);
    if (a == b) continue;
    Eigen::Vector3d t = normals[a].cross(normals[b]);
    if (t.norm() < 1e-12) continue;
    t.normalize();
    std::size_t count = 0;
    std::vector<bool> mask(n);
    for (std::size_t i = 0; i < n; ++i) {
      mask[i] = std::abs(t.dot(normals[i])) < p.threshold;
      count += mask[i];
    }
    if (count > best_count) {
      best_count = count;
      best = std::move(mask);
    }
  }
  if (best_count == 0) return n;
  // Refine t on all inliers (the direction most orthogonal to their normals), then
  // classify once more.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i)
    if (best[i]) A += normals[i] * normals[i].transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
  const Eigen::Vector3d t = eig.eigenvectors().col(0);
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    inlier[i] = std::abs(t.dot(normals[i])) < p.threshold;
    count += inlier[i];
  }
  return count;
}

}  // namespace efio::geometry
