#pragma once
// Auto-exposure for the APS frames, as the Ultimate SLAM paper added to the DAVIS driver: a
// proportional controller on the mean intensity. The intensity of an unsaturated frame is
// proportional to the exposure, so the correction is relative: each frame the exposure is
// scaled by 1 + gain·(target − mean)/mean, at most by max_step either way, within bounds.
#include <optional>

#include <opencv2/core/mat.hpp>

namespace efio::davis {

struct AutoExposureParams {
  bool enabled = true;
  double target = 70;        ///< mean 8-bit intensity to reach
  double gain = 0.6;         ///< of the relative error corrected per frame
  double tolerance = 3;      ///< no change while |mean − target| is within this
  double max_step = 2.0;     ///< largest factor per frame (a black or white frame)
  double min_us = 10;        ///< exposure bounds
  double max_us = 30000;
};

class AutoExposure {
 public:
  explicit AutoExposure(const AutoExposureParams& p = {});
  /// The exposure (µs) to set after a frame taken with `current_us`, or nullopt to keep it.
  std::optional<double> update(const cv::Mat& image, double current_us) const;
  const AutoExposureParams& params() const { return p_; }

 private:
  AutoExposureParams p_;
};

}  // namespace efio::davis
