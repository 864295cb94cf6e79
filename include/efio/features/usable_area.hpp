#pragma once
// The usable area of a standard frame: where a feature's patch sees neither saturated nor
// near-black pixels. A corner on the border of a saturated region is where the clipping
// cuts the texture, not a point of the scene (and when the region is fixed on the sensor,
// glare, it does not move at all), and a patch in near-black noise tracks the noise; so
// neither is detected nor tracked there. But a near-black pixel near a lit area is the
// dark side of an edge, not noise: a black object in a well exposed frame (the shapes of
// the Event Camera Dataset at a short exposure, or efio_sim's at a frame gain of 0.3 had
// every corner masked). So only a near-black pixel with no lit area within two margins is
// noise, and a patch may reach one margin into the black beside a lit area. Lit: at least
// edge_dn and not clipped, over a 3x3 neighbourhood (a hot pixel in the dark is no area).
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace efio::features {

struct UsableAreaParams {
  int saturated_dn = 250;  ///< 8-bit value at or above which a pixel is clipped
  int dark_dn = 6;         ///< at or below: noise, not texture, unless near a lit area:
  int edge_dn = 24;        ///< lit: at least this (and below saturated_dn) over 3x3 pixels
  int margin = 12;         ///< px: half the KLT patch; a usable pixel has no unusable one this close
};

/// Writes into `usable` (CV_8U, 255 = usable) the pixels whose (2 margin + 1)² patch holds
/// no clipped pixel and no near-black one without a lit area within 2 margin of it;
/// returns the usable fraction of the image.
inline double usableArea(const cv::Mat& image, cv::Mat& usable, const UsableAreaParams& p = {}) {
  CV_Assert(image.type() == CV_8UC1);
  const auto box = [](int half) { return cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * half + 1, 2 * half + 1)); };
  cv::Mat lit;  // box min and max filters (separable)
  cv::erode(image, lit, box(1), cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  lit = (lit >= p.edge_dn) & (lit < p.saturated_dn);
  cv::dilate(lit, lit, box(2 * p.margin), cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  usable = (image < p.saturated_dn) & ((image > p.dark_dn) | lit);
  // Eroding the usable set by the patch.
  if (p.margin > 0) cv::erode(usable, usable, box(p.margin), cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  return static_cast<double>(cv::countNonZero(usable)) / static_cast<double>(image.total());
}

}  // namespace efio::features
