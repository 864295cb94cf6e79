#pragma once
// Debug pictures of the tracks, as in figure 3 of the paper: persistent features in green,
// candidates in blue, each track's recent history as a coloured line.
#include <opencv2/imgproc.hpp>

#include "efio/features/frontend.hpp"

namespace efio::features {

/// `tail`: how many of the latest observations of each track to draw.
inline cv::Mat drawTracks(const cv::Mat& image8, const std::vector<Track>& tracks, int scale = 2, std::size_t tail = 10) {
  cv::Mat colour;
  cv::cvtColor(image8, colour, cv::COLOR_GRAY2BGR);
  cv::resize(colour, colour, cv::Size(), scale, scale, cv::INTER_NEAREST);
  auto at = [scale](const Eigen::Vector2f& p) { return cv::Point2f((p.x() + 0.5f) * scale, (p.y() + 0.5f) * scale); };
  for (const Track& t : tracks) {
    const cv::Scalar line((t.id * 67) % 200 + 55, (t.id * 131) % 200 + 55, (t.id * 29) % 200 + 55);
    const std::size_t first = t.history.size() > tail ? t.history.size() - tail : 1;
    for (std::size_t k = std::max<std::size_t>(first, 1); k < t.history.size(); ++k)
      cv::line(colour, at(t.history[k - 1].px), at(t.history[k].px), line, 1, cv::LINE_AA);
    cv::circle(colour, at(t.px), 2 * scale, t.persistent ? cv::Scalar(0, 220, 0) : cv::Scalar(255, 80, 0), 1, cv::LINE_AA);
  }
  return colour;
}

}  // namespace efio::features
