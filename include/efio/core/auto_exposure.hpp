#pragma once
// Auto-exposure for frames, as the Ultimate SLAM paper added to the DAVIS driver: a
// proportional controller on the mean intensity. The intensity of an unsaturated frame is
// proportional to the exposure, so the correction is relative: each frame the exposure is
// scaled by 1 + gain·(target − mean)/mean, at most by max_step either way, within bounds.
// The DAVIS source drives the camera with it; efio_sim's frames follow it when asked.
#include <algorithm>
#include <cmath>
#include <optional>

#include <opencv2/core.hpp>

#include "efio/core/error.hpp"

namespace efio {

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
  explicit AutoExposure(const AutoExposureParams& p = {}) : p_(p) {
    if (!(p.target > 0 && p.target < 255)) throw ConfigError("auto-exposure target must be within (0, 255)");
    if (!(p.gain > 0 && p.gain <= 1)) throw ConfigError("auto-exposure gain must be within (0, 1]");
    if (!(p.max_step > 1)) throw ConfigError("auto-exposure max_step must be above 1");
    if (!(p.min_us > 0 && p.max_us >= p.min_us)) throw ConfigError("auto-exposure bounds must satisfy 0 < min_us <= max_us");
  }

  /// The exposure (µs) to set after a frame taken with `current_us`, or nullopt to keep it.
  std::optional<double> update(const cv::Mat& image, double current_us) const {
    if (!p_.enabled || image.empty()) return std::nullopt;
    const double mean = cv::mean(image)[0];
    if (std::abs(mean - p_.target) <= p_.tolerance) return std::nullopt;
    const double factor = std::clamp(1.0 + p_.gain * (p_.target - mean) / std::max(mean, 1.0), 1.0 / p_.max_step, p_.max_step);
    const double next = std::clamp(current_us * factor, p_.min_us, p_.max_us);
    if (std::abs(next - current_us) < 1.0) return std::nullopt;  // at a bound: nothing to write
    return next;
  }
  const AutoExposureParams& params() const { return p_; }

 private:
  AutoExposureParams p_;
};

}  // namespace efio
