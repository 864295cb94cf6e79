#pragma once
// Feature detection: FAST corners spread evenly by a bucketing grid (paper: threshold 50,
// 32×32 px buckets). A Detector policy satisfies the concept below.
#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <opencv2/features2d.hpp>

namespace efio::features {

template <class D>
concept Detector = requires(D d, const cv::Mat& image, std::span<const Eigen::Vector2f> tracked,
                            std::vector<Eigen::Vector2f>& out) {
  typename D::Params;
  d.detect(image, tracked, out);
};

/// A detector that can keep to a mask (CV_8U, non-zero where corners may be; empty:
/// anywhere). The frontend filters the corners of other detectors itself.
template <class D>
concept MaskedDetector = Detector<D> && requires(D d, const cv::Mat& image, const cv::Mat& mask, std::span<const Eigen::Vector2f> tracked,
                                                 std::vector<Eigen::Vector2f>& out) { d.detect(image, mask, tracked, out); };

class FastGridDetector {
 public:
  struct Params {
    int threshold = 50;       ///< FAST intensity threshold (8-bit)
    int bucket = 32;          ///< px, side of a bucket
    int per_bucket = 2;       ///< at most this many new features per bucket
    int border = 12;          ///< px kept free at the image border (half the KLT patch)
    int max_features = 150;   ///< new + tracked
    /// Dim or low-contrast images (a dark frame, the dark part of an HDR scene): the
    /// threshold scales with the standard deviation of the (usable) image over this many
    /// DN, down to `min_threshold`; at or above it the threshold is as given. 0: off.
    double contrast_reference = 40.0;
    int min_threshold = 12;
  };
  FastGridDetector() = default;
  explicit FastGridDetector(Params p) : p_(p) {}
  const Params& params() const { return p_; }

  /// Appends to `out` new corners in buckets holding no tracked feature, strongest first.
  void detect(const cv::Mat& image, std::span<const Eigen::Vector2f> tracked, std::vector<Eigen::Vector2f>& out) const {
    detect(image, cv::Mat(), tracked, out);
  }
  /// The same, only where `mask` is non-zero (empty: everywhere).
  void detect(const cv::Mat& image, const cv::Mat& mask, std::span<const Eigen::Vector2f> tracked, std::vector<Eigen::Vector2f>& out) const {
    if (image.empty()) return;
    const int bw = (image.cols + p_.bucket - 1) / p_.bucket, bh = (image.rows + p_.bucket - 1) / p_.bucket;
    std::vector<int> count(static_cast<std::size_t>(bw * bh), 0);
    auto cell = [&](float x, float y) {
      const int cx = std::clamp(static_cast<int>(x) / p_.bucket, 0, bw - 1), cy = std::clamp(static_cast<int>(y) / p_.bucket, 0, bh - 1);
      return static_cast<std::size_t>(cy * bw + cx);
    };
    for (const auto& t : tracked) count[cell(t.x(), t.y())] = p_.per_bucket;  // occupied: no detection there
    int budget = p_.max_features - static_cast<int>(tracked.size());
    if (budget <= 0) return;
    keypoints_.clear();
    int threshold = p_.threshold;
    if (p_.contrast_reference > 0) {
      cv::Scalar mean, stddev;
      cv::meanStdDev(image, mean, stddev, mask);
      threshold = std::clamp(static_cast<int>(std::lround(p_.threshold * stddev[0] / p_.contrast_reference)), std::min(p_.min_threshold, p_.threshold),
                             p_.threshold);
    }
    cv::FAST(image, keypoints_, threshold, true);
    std::sort(keypoints_.begin(), keypoints_.end(), [](const cv::KeyPoint& a, const cv::KeyPoint& b) { return a.response > b.response; });
    for (const auto& k : keypoints_) {
      if (budget == 0) break;
      const float x = k.pt.x, y = k.pt.y;
      if (x < p_.border || y < p_.border || x >= image.cols - p_.border || y >= image.rows - p_.border) continue;
      if (!mask.empty() && mask.at<std::uint8_t>(static_cast<int>(y), static_cast<int>(x)) == 0) continue;
      int& c = count[cell(x, y)];
      if (c >= p_.per_bucket) continue;
      ++c;
      --budget;
      out.emplace_back(x, y);
    }
  }

 private:
  Params p_;
  mutable std::vector<cv::KeyPoint> keypoints_;
};

static_assert(MaskedDetector<FastGridDetector>);

}  // namespace efio::features
