#pragma once
// Minimal line and box plots drawn with OpenCV, for efio_run's reports.
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "efio/plugins/image/image_file.hpp"

namespace efio::examples {

struct Series {
  std::string label;
  std::vector<double> x, y;
  cv::Scalar color;
};

class Plot {
 public:
  Plot(std::string title, std::string xlabel, std::string ylabel, bool equal_axes = false)
      : title_(std::move(title)), xlabel_(std::move(xlabel)), ylabel_(std::move(ylabel)), equal_(equal_axes) {}
  void add(Series s) { series_.push_back(std::move(s)); }

  void save(const std::string& path) const {
    cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (const auto& s : series_)
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        x0 = std::min(x0, s.x[i]), x1 = std::max(x1, s.x[i]);
        y0 = std::min(y0, s.y[i]), y1 = std::max(y1, s.y[i]);
      }
    if (x0 > x1) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    if (x1 - x0 < 1e-9) x1 = x0 + 1;
    if (y1 - y0 < 1e-9) y1 = y0 + 1;
    const double px = (x1 - x0) * 0.05, py = (y1 - y0) * 0.05;
    x0 -= px, x1 += px, y0 -= py, y1 += py;
    const int L = 80, R = kW - 20, T = 40, B = kH - 60;
    if (equal_) {  // same metres per pixel on both axes
      const double s = std::max((x1 - x0) / (R - L), (y1 - y0) / (B - T));
      const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
      x0 = cx - s * (R - L) / 2, x1 = cx + s * (R - L) / 2, y0 = cy - s * (B - T) / 2, y1 = cy + s * (B - T) / 2;
    }
    auto X = [&](double x) { return static_cast<int>(L + (x - x0) / (x1 - x0) * (R - L)); };
    auto Y = [&](double y) { return static_cast<int>(B - (y - y0) / (y1 - y0) * (B - T)); };
    axes(img, L, R, T, B, x0, x1, y0, y1);
    int legend = T + 10;
    for (const auto& s : series_) {
      std::vector<cv::Point> pts;
      for (std::size_t i = 0; i < s.x.size(); ++i) pts.emplace_back(X(s.x[i]), Y(s.y[i]));
      if (pts.size() > 1) cv::polylines(img, pts, false, s.color, 2, cv::LINE_AA);
      cv::line(img, {R - 170, legend}, {R - 140, legend}, s.color, 2);
      cv::putText(img, s.label, {R - 132, legend + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      legend += 20;
    }
    write(img, path);
  }

  /// Box plot: one box (quartiles, median, 5–95 % whiskers) per group.
  static void boxes(const std::string& path, const std::string& title, const std::string& xlabel, const std::string& ylabel,
                    const std::vector<std::string>& groups, const std::vector<std::vector<double>>& values) {
    cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
    double y1 = 0;
    for (const auto& v : values)
      for (double x : v) y1 = std::max(y1, x);
    if (y1 <= 0) y1 = 1;
    y1 *= 1.05;
    const int L = 80, R = kW - 20, T = 40, B = kH - 60;
    Plot p(title, xlabel, ylabel);
    p.axes(img, L, R, T, B, 0, static_cast<double>(groups.size()), 0, y1, false);
    auto Y = [&](double y) { return static_cast<int>(B - y / y1 * (B - T)); };
    const double w = static_cast<double>(R - L) / static_cast<double>(std::max<std::size_t>(1, groups.size()));
    for (std::size_t g = 0; g < groups.size(); ++g) {
      const int cx = static_cast<int>(L + (static_cast<double>(g) + 0.5) * w), half = static_cast<int>(w * 0.25);
      cv::putText(img, groups[g], {cx - 20, B + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      std::vector<double> v = values[g];
      if (v.empty()) continue;
      std::sort(v.begin(), v.end());
      auto q = [&](double f) { return v[static_cast<std::size_t>(f * static_cast<double>(v.size() - 1))]; };
      const cv::Scalar c(180, 90, 30);
      cv::line(img, {cx, Y(q(0.05))}, {cx, Y(q(0.95))}, c, 1);
      cv::rectangle(img, {cx - half, Y(q(0.75))}, {cx + half, Y(q(0.25))}, c, 2);
      cv::line(img, {cx - half, Y(q(0.5))}, {cx + half, Y(q(0.5))}, cv::Scalar(0, 0, 200), 2);
    }
    write(img, path);
  }

 private:
  static constexpr int kW = 720, kH = 480;

  void axes(cv::Mat& img, int L, int R, int T, int B, double x0, double x1, double y0, double y1, bool x_ticks = true) const {
    const cv::Scalar black(0, 0, 0), grey(220, 220, 220);
    cv::rectangle(img, {L, T}, {R, B}, black, 1);
    char buf[32];
    for (int k = 0; k <= 4; ++k) {
      const int y = B - k * (B - T) / 4;
      cv::line(img, {L + 1, y}, {R - 1, y}, grey, 1);
      std::snprintf(buf, sizeof buf, "%.3g", y0 + k * (y1 - y0) / 4);
      cv::putText(img, buf, {5, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1, cv::LINE_AA);
      if (!x_ticks) continue;
      const int x = L + k * (R - L) / 4;
      std::snprintf(buf, sizeof buf, "%.3g", x0 + k * (x1 - x0) / 4);
      cv::putText(img, buf, {x - 10, B + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1, cv::LINE_AA);
    }
    cv::putText(img, title_, {L, T - 15}, cv::FONT_HERSHEY_SIMPLEX, 0.55, black, 1, cv::LINE_AA);
    cv::putText(img, xlabel_, {(L + R) / 2 - 40, B + 45}, cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
    cv::putText(img, ylabel_, {L + 5, T + 15}, cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
  }

  static void write(const cv::Mat& img, const std::string& path) {
    image::writePng(path, img);
  }

  std::string title_, xlabel_, ylabel_;
  bool equal_;
  std::vector<Series> series_;
};

}  // namespace efio::examples
