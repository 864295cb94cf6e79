#pragma once
// The usable area of a standard frame: where a feature's patch sees neither saturated nor
// near-black pixels. A corner on the border of a saturated region is where the clipping
// cuts the texture, not a point of the scene (and when the region is fixed on the sensor,
// glare, it does not move at all), and a patch in near-black noise tracks the noise; so
// neither is detected nor tracked there.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace efio::features {

struct UsableAreaParams {
  int saturated_dn = 250;  ///< 8-bit value at or above which a pixel is clipped
  int dark_dn = 6;         ///< at or below: noise, not texture
  int margin = 12;         ///< px: half the KLT patch; a usable pixel has no unusable one this close
};

/// Writes into `usable` (CV_8U, 255 = usable) the pixels whose (2 margin + 1)² patch holds
/// no clipped or near-black pixel; returns the usable fraction of the image.
inline double usableArea(const cv::Mat& image, cv::Mat& usable, const UsableAreaParams& p = {}) {
  CV_Assert(image.type() == CV_8UC1);
  cv::inRange(image, cv::Scalar(p.dark_dn + 1), cv::Scalar(p.saturated_dn - 1), usable);
  if (p.margin > 0) {
    // Eroding the usable set by the patch: separable min filter (a box kernel).
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * p.margin + 1, 2 * p.margin + 1));
    cv::erode(usable, usable, kernel, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  }
  return static_cast<double>(cv::countNonZero(usable)) / static_cast<double>(image.total());
}

}  // namespace efio::features
