#pragma once
// Depth sources for motion compensation: the scene depth Z(x) used to warp each event
// (paper eq. 1). Each is a policy satisfying the DepthSource concept. They are updated
// with the landmarks in view of the event camera at the frame time and give the renderer
// an inverse-depth map: one value for the whole image, or one per pixel.
#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <opencv2/imgproc.hpp>

#include "efio/core/error.hpp"

namespace efio::events {

/// A landmark seen by the event camera at the frame time: its pixel and depth (m).
struct LandmarkInView {
  Eigen::Vector2f pixel;
  float depth;
};

/// What the renderer reads: a constant inverse depth, or one per pixel (row-major).
struct InverseDepthMap {
  float constant = 0.5f;
  const float* per_pixel = nullptr;
  /// At pixel index `i` (y · width + x).
  float at(std::size_t i) const { return per_pixel ? per_pixel[i] : constant; }
};

template <class D>
concept DepthSource = requires(D d, const D cd, std::span<const LandmarkInView> landmarks, int width, int height) {
  typename D::Params;
  d.update(landmarks, width, height);
  { cd.inverseDepth() } -> std::same_as<InverseDepthMap>;
};

namespace detail {
inline bool validDepth(float z) { return std::isfinite(z) && z > 0.0f; }
inline void checkFallback(double depth, const char* who) {
  if (!(std::isfinite(depth) && depth > 0.0))
    throw ConfigError(std::string(who) + ": the depth must be positive and finite");
}
}  // namespace detail

/// One depth for the whole scene, never updated.
class ConstantDepth {
 public:
  struct Params {
    double depth = 2.0;  ///< m
  };
  ConstantDepth() : ConstantDepth(Params{}) {}
  explicit ConstantDepth(Params p) : p_(p) { detail::checkFallback(p.depth, "ConstantDepth"); }
  void update(std::span<const LandmarkInView>, int, int) {}
  InverseDepthMap inverseDepth() const { return {static_cast<float>(1.0 / p_.depth), nullptr}; }

 private:
  Params p_;
};

/// The paper's default: the median depth of the landmarks in view. With fewer than
/// `min_landmarks` valid ones (or none: the start), the last median, else `fallback_depth`.
class MedianLandmarkDepth {
 public:
  struct Params {
    double fallback_depth = 2.0;  ///< m, before any landmark is known
    std::size_t min_landmarks = 3;
  };
  MedianLandmarkDepth() : MedianLandmarkDepth(Params{}) {}
  explicit MedianLandmarkDepth(Params p) : p_(p), depth_(static_cast<float>(p.fallback_depth)) {
    detail::checkFallback(p.fallback_depth, "MedianLandmarkDepth");
  }
  void update(std::span<const LandmarkInView> landmarks, int, int) {
    depths_.clear();
    for (const auto& l : landmarks)
      if (detail::validDepth(l.depth)) depths_.push_back(l.depth);  // NaN or <= 0: skipped
    if (depths_.size() < p_.min_landmarks) return;
    const auto mid = depths_.begin() + static_cast<std::ptrdiff_t>(depths_.size() / 2);
    std::nth_element(depths_.begin(), mid, depths_.end());
    depth_ = *mid;
  }
  InverseDepthMap inverseDepth() const { return {1.0f / depth_, nullptr}; }
  float depth() const { return depth_; }

 private:
  Params p_;
  float depth_;
  std::vector<float> depths_;
};

/// The exact variant the paper names: depth interpolated linearly on the image plane
/// between the reprojected landmarks (Delaunay triangles, barycentric weights), evaluated
/// on a grid of `cell` pixels; outside the landmarks' convex hull, their median.
class InterpolatedDepth {
 public:
  struct Params {
    double fallback_depth = 2.0;
    int cell = 4;  ///< px; the grid on which the interpolation is evaluated
  };
  InterpolatedDepth() : InterpolatedDepth(Params{}) {}
  explicit InterpolatedDepth(Params p) : p_(p), median_(MedianLandmarkDepth::Params{p.fallback_depth, 1}) {
    if (p.cell < 1) throw ConfigError("InterpolatedDepth: cell must be at least 1 px");
  }

  void update(std::span<const LandmarkInView> landmarks, int width, int height) {
    median_.update(landmarks, width, height);
    inv_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 1.0f / median_.depth());
    std::vector<LandmarkInView> valid;
    for (const auto& l : landmarks)
      if (detail::validDepth(l.depth) && l.pixel.x() >= 0 && l.pixel.y() >= 0 && l.pixel.x() < width && l.pixel.y() < height)
        valid.push_back(l);
    if (valid.size() < 3) return;
    cv::Subdiv2D subdiv(cv::Rect(0, 0, width, height));
    std::vector<float> depth_of_vertex(4, 0.0f);  // Subdiv2D's first vertices are virtual
    for (const auto& l : valid) {
      const int id = subdiv.insert(cv::Point2f(l.pixel.x(), l.pixel.y()));
      if (id >= static_cast<int>(depth_of_vertex.size())) depth_of_vertex.resize(static_cast<std::size_t>(id) + 1, 0.0f);
      depth_of_vertex[static_cast<std::size_t>(id)] = l.depth;  // a duplicate pixel keeps the last depth
    }
    const int c = p_.cell;
    for (int gy = 0; gy < height; gy += c)
      for (int gx = 0; gx < width; gx += c) {
        const cv::Point2f q(std::min<float>(gx + 0.5f * c, width - 1), std::min<float>(gy + 0.5f * c, height - 1));
        const float z = interpolate(subdiv, depth_of_vertex, q);
        if (!detail::validDepth(z)) continue;
        for (int y = gy; y < std::min(gy + c, height); ++y)
          std::fill_n(inv_.begin() + static_cast<std::ptrdiff_t>(y * width + gx), std::min(c, width - gx), 1.0f / z);
      }
  }

  InverseDepthMap inverseDepth() const {
    if (inv_.empty()) return median_.inverseDepth();
    return {1.0f / median_.depth(), inv_.data()};
  }

 private:
  // Barycentric interpolation in the Delaunay triangle containing q; NaN outside the hull.
  static float interpolate(cv::Subdiv2D& subdiv, const std::vector<float>& depth, cv::Point2f q) {
    int edge = 0, vertex = 0;
    const int where = subdiv.locate(q, edge, vertex);
    if (where == cv::Subdiv2D::PTLOC_VERTEX) return vertex < static_cast<int>(depth.size()) && vertex >= 4 ? depth[static_cast<std::size_t>(vertex)] : NAN;
    if (where != cv::Subdiv2D::PTLOC_INSIDE && where != cv::Subdiv2D::PTLOC_ON_EDGE) return NAN;
    int v[3];
    cv::Point2f p[3];
    int e = edge;
    for (int k = 0; k < 3; ++k) {
      v[k] = subdiv.edgeOrg(e, &p[k]);
      e = subdiv.getEdge(e, cv::Subdiv2D::NEXT_AROUND_LEFT);
    }
    for (int k = 0; k < 3; ++k)
      if (v[k] < 4) return NAN;  // a triangle touching the virtual outer vertices: outside the hull
    const float d = (p[1].y - p[2].y) * (p[0].x - p[2].x) + (p[2].x - p[1].x) * (p[0].y - p[2].y);
    if (std::abs(d) < 1e-9f) return NAN;
    const float w0 = ((p[1].y - p[2].y) * (q.x - p[2].x) + (p[2].x - p[1].x) * (q.y - p[2].y)) / d;
    const float w1 = ((p[2].y - p[0].y) * (q.x - p[2].x) + (p[0].x - p[2].x) * (q.y - p[2].y)) / d;
    const float w2 = 1.0f - w0 - w1;
    return w0 * depth[static_cast<std::size_t>(v[0])] + w1 * depth[static_cast<std::size_t>(v[1])] +
           w2 * depth[static_cast<std::size_t>(v[2])];
  }

  Params p_;
  MedianLandmarkDepth median_;
  std::vector<float> inv_;
};

static_assert(DepthSource<ConstantDepth>);
static_assert(DepthSource<MedianLandmarkDepth>);
static_assert(DepthSource<InterpolatedDepth>);

}  // namespace efio::events
