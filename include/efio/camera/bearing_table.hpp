#pragma once
// A per-pixel table of undistorted bearings, so the event hot loop never inverts the
// distortion model: bearing of pixel (x, y) = (bx[i], by[i], 1) with i = y * width + x.
#include <cstddef>
#include <vector>

#include "efio/camera/camera.hpp"

namespace efio::camera {

class BearingTable {
 public:
  BearingTable() = default;
  explicit BearingTable(const Camera& camera) : width_(camera.width()), height_(camera.height()) {
    const std::size_t n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
    bx_.resize(n);
    by_.resize(n);
    for (int y = 0; y < height_; ++y) {
      for (int x = 0; x < width_; ++x) {
        const Eigen::Vector2d xn = camera.undistortToNormalized(Eigen::Vector2d(x, y));
        const std::size_t i = index(x, y);
        bx_[i] = static_cast<float>(xn.x());
        by_[i] = static_cast<float>(xn.y());
      }
    }
  }

  int width() const { return width_; }
  int height() const { return height_; }
  std::size_t index(int x, int y) const {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x);
  }
  /// Normalised-plane x and y of every pixel, row-major.
  const float* bx() const { return bx_.data(); }
  const float* by() const { return by_.data(); }

 private:
  int width_ = 0;
  int height_ = 0;
  std::vector<float> bx_;
  std::vector<float> by_;
};

}  // namespace efio::camera
