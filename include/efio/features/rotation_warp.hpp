#pragma once
// An image as it would look after a pure rotation of the camera: the frontend warps each
// anchor image by the rotation since it was taken before tracking from it, so the KLT
// only has to find the translation's (small) motion.
//
// The per-pixel map (undistort, rotate, distort) is smooth, so it is computed exactly on a
// grid of nodes every `kStep` pixels and interpolated bilinearly in between: 16 times
// fewer projections than a per-pixel map, for an error below 0.05 px (worst, in the
// corners) with the DAVIS 240C's lens at rotations of 0.1 rad, far below the tracks' own
// 0.14 px (tests/plugins/test_frontend.cpp). Anchors are at most a few frames old, so
// their rotations are a few hundredths of a radian. Every 8 px would be 0.12 px.
#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "efio/camera/camera.hpp"
#include "efio/core/se3.hpp"

namespace efio::features {

class RotationWarp {
 public:
  static constexpr int kStep = 4;  ///< pixels between exactly projected nodes

  explicit RotationWarp(const camera::Camera& camera) : camera_(camera) {
    nodes_u_ = (camera.width() - 1 + kStep - 1) / kStep + 1;
    nodes_v_ = (camera.height() - 1 + kStep - 1) / kStep + 1;
    for (int j = 0; j < nodes_v_; ++j)
      for (int i = 0; i < nodes_u_; ++i) node_bearings_.push_back(camera.backProject(Eigen::Vector2d(i * kStep, j * kStep)));
    node_px_.resize(node_bearings_.size());
    map_x_.create(camera.height(), camera.width(), CV_32F);
    map_y_.create(camera.height(), camera.width(), CV_32F);
  }

  /// `source` seen by the camera rotated by R_source_target: pixel u of the result shows
  /// what `source` has at project(R_source_target · backProject(u)). Outside: black.
  const cv::Mat& apply(const cv::Mat& source, const SO3& R_source_target) {
    computeMap(R_source_target);
    cv::remap(source, warped_, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    return warped_;
  }

  /// The map of the last apply(): where each pixel of the result samples the source.
  const cv::Mat& mapX() const { return map_x_; }
  const cv::Mat& mapY() const { return map_y_; }

 private:
  void computeMap(const SO3& R_source_target) {
    const Eigen::Matrix3d R = R_source_target.matrix();
    bool all_nodes = true;
    for (std::size_t n = 0; n < node_bearings_.size(); ++n) {
      const auto px = camera_.project(R * node_bearings_[n]);
      all_nodes = all_nodes && px.has_value();
      node_px_[n] = px ? Eigen::Vector2f(px->cast<float>()) : Eigen::Vector2f::Zero();
    }
    if (!all_nodes) return exactMap(R);  // a ray misses the source camera: no grid to trust
    std::vector<Eigen::Vector2f>& row = row_px_;
    row.resize(static_cast<std::size_t>(nodes_u_));
    constexpr float kInvStep = 1.0f / kStep;
    for (int v = 0; v < camera_.height(); ++v) {
      // The nodes interpolated to this row, then along it.
      const int j = v / kStep;
      const float b = static_cast<float>(v - j * kStep) * kInvStep;
      const Eigen::Vector2f* top = &node_px_[static_cast<std::size_t>(j * nodes_u_)];
      const Eigen::Vector2f* bottom = top + nodes_u_;
      for (int i = 0; i < nodes_u_; ++i) row[static_cast<std::size_t>(i)] = top[i] + b * (bottom[i] - top[i]);
      float* mx = map_x_.ptr<float>(v);
      float* my = map_y_.ptr<float>(v);
      // Node by node, its kStep pixels (no division per pixel; the same arithmetic).
      for (int i = 0, u0 = 0; u0 < camera_.width(); ++i, u0 += kStep) {
        const Eigen::Vector2f& p0 = row[static_cast<std::size_t>(i)];
        const Eigen::Vector2f& p1 = row[static_cast<std::size_t>(i) + 1];
        const float dx = p1.x() - p0.x(), dy = p1.y() - p0.y();
        const int n = std::min(kStep, camera_.width() - u0);
        for (int k = 0; k < n; ++k) {
          const float a = static_cast<float>(k) * kInvStep;
          mx[u0 + k] = p0.x() + a * dx;
          my[u0 + k] = p0.y() + a * dy;
        }
      }
    }
  }

  void exactMap(const Eigen::Matrix3d& R) {
    for (int v = 0; v < camera_.height(); ++v) {
      float* mx = map_x_.ptr<float>(v);
      float* my = map_y_.ptr<float>(v);
      for (int u = 0; u < camera_.width(); ++u) {
        const auto px = camera_.project(R * camera_.backProject(Eigen::Vector2d(u, v)));
        mx[u] = px ? static_cast<float>(px->x()) : -1.0f;
        my[u] = px ? static_cast<float>(px->y()) : -1.0f;
      }
    }
  }

  camera::Camera camera_;
  int nodes_u_ = 0, nodes_v_ = 0;
  std::vector<Eigen::Vector3d> node_bearings_;
  std::vector<Eigen::Vector2f> node_px_, row_px_;
  cv::Mat map_x_, map_y_, warped_;
};

}  // namespace efio::features
