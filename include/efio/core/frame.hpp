#pragma once
#include <optional>

#include <opencv2/core/mat.hpp>

#include "efio/core/time.hpp"

namespace efio {

/// A standard (APS) frame: an 8-bit grey image with its timestamp.
struct Frame {
  Timestamp t = 0;
  cv::Mat image;                      ///< CV_8UC1
  std::optional<Duration> exposure;   ///< exposure time, when the source knows it
};

}  // namespace efio
