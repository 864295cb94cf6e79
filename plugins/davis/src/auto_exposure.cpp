#include "efio/plugins/davis/auto_exposure.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>

#include "efio/core/error.hpp"

namespace efio::davis {

AutoExposure::AutoExposure(const AutoExposureParams& p) : p_(p) {
  if (!(p.target > 0 && p.target < 255)) throw ConfigError("auto-exposure target must be within (0, 255)");
  if (!(p.gain > 0 && p.gain <= 1)) throw ConfigError("auto-exposure gain must be within (0, 1]");
  if (!(p.max_step > 1)) throw ConfigError("auto-exposure max_step must be above 1");
  if (!(p.min_us > 0 && p.max_us >= p.min_us)) throw ConfigError("auto-exposure bounds must satisfy 0 < min_us <= max_us");
}

std::optional<double> AutoExposure::update(const cv::Mat& image, double current_us) const {
  if (!p_.enabled || image.empty()) return std::nullopt;
  const double mean = cv::mean(image)[0];
  if (std::abs(mean - p_.target) <= p_.tolerance) return std::nullopt;
  const double factor = std::clamp(1.0 + p_.gain * (p_.target - mean) / std::max(mean, 1.0), 1.0 / p_.max_step, p_.max_step);
  const double next = std::clamp(current_us * factor, p_.min_us, p_.max_us);
  if (std::abs(next - current_us) < 1.0) return std::nullopt;  // at a bound: nothing to write
  return next;
}

}  // namespace efio::davis
