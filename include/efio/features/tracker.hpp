#pragma once
// Feature tracking between consecutive images: pyramidal Lucas-Kanade (paper: 2 levels,
// 24×24 patch) from a predicted position, with a forward-backward consistency check and
// rejection of tracks that leave the image. A Tracker policy satisfies the concept below.
#include <cmath>
#include <concepts>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <opencv2/video/tracking.hpp>

namespace efio::features {

template <class T>
concept Tracker = requires(T t, const cv::Mat& prev, const cv::Mat& next, std::span<const Eigen::Vector2f> from,
                           std::vector<Eigen::Vector2f>& to, std::vector<bool>& ok) {
  typename T::Params;
  t.track(prev, next, from, to, ok);
};

/// A tracker that works on images prepared once (for the KLT: the image pyramid and its
/// derivatives). The frontend prepares the current image once per frame and each anchor
/// image once, instead of once per call and direction.
template <class T>
concept PreparedTracker = Tracker<T> && requires(T t, const cv::Mat& image, typename T::Prepared& prepared,
                                                 const typename T::Prepared& a, std::span<const Eigen::Vector2f> from,
                                                 std::vector<Eigen::Vector2f>& to, std::vector<bool>& ok) {
  t.prepare(image, prepared);
  t.track(a, a, from, to, ok);
};

/// What a tracker prepares an image into (nothing for one that does not).
template <class T>
struct PreparedImageOf {
  struct type {};
};
template <PreparedTracker T>
struct PreparedImageOf<T> {
  using type = typename T::Prepared;
};
template <class T>
using PreparedImage = typename PreparedImageOf<T>::type;

class PyramidalKlt {
 public:
  struct Params {
    int levels = 2;                 ///< pyramid levels (OpenCV maxLevel = levels − 1)
    int patch = 24;                 ///< px, window side
    int iterations = 30;
    double epsilon = 0.01;
    double max_forward_backward = 1.0;  ///< px, tracking back must land this close to the start
    int border = 4;                 ///< px; tracks closer to the border are dropped
  };
  PyramidalKlt() = default;
  explicit PyramidalKlt(Params p) : p_(p) {}
  const Params& params() const { return p_; }

  /// An image's pyramid with its derivatives, as OpenCV's tracker takes it.
  using Prepared = std::vector<cv::Mat>;

  void prepare(const cv::Mat& image, Prepared& out) const {
    out.clear();
    if (!image.empty()) cv::buildOpticalFlowPyramid(image, out, cv::Size(p_.patch, p_.patch), p_.levels - 1, true);
  }

  /// Tracks `from` (in prev) into next. `to` holds the predicted positions on input (or is
  /// empty: no prediction) and the tracked ones on output; `ok` says which survived.
  void track(const cv::Mat& prev, const cv::Mat& next, std::span<const Eigen::Vector2f> from, std::vector<Eigen::Vector2f>& to,
             std::vector<bool>& ok) const {
    Prepared a, b;
    prepare(prev, a);
    prepare(next, b);
    track(a, b, from, to, ok);
  }

  /// The same between prepared images (the same result: OpenCV builds the same pyramids
  /// and derivatives itself when given plain images).
  void track(const Prepared& prev, const Prepared& next, std::span<const Eigen::Vector2f> from, std::vector<Eigen::Vector2f>& to,
             std::vector<bool>& ok) const {
    const std::size_t n = from.size();
    ok.assign(n, false);
    if (n == 0 || prev.empty() || next.empty()) {
      to.assign(n, Eigen::Vector2f::Zero());
      return;
    }
    std::vector<cv::Point2f> p0(n), p1(n), back(n);
    for (std::size_t i = 0; i < n; ++i) {
      p0[i] = {from[i].x(), from[i].y()};
      p1[i] = to.size() == n ? cv::Point2f(to[i].x(), to[i].y()) : p0[i];
    }
    std::vector<unsigned char> st1, st2;
    std::vector<float> err;
    const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, p_.iterations, p_.epsilon);
    const cv::Size win(p_.patch, p_.patch);
    cv::calcOpticalFlowPyrLK(prev, next, p0, p1, st1, err, win, p_.levels - 1, term, cv::OPTFLOW_USE_INITIAL_FLOW);
    back = p0;
    cv::calcOpticalFlowPyrLK(next, prev, p1, back, st2, err, win, p_.levels - 1, term, cv::OPTFLOW_USE_INITIAL_FLOW);
    to.resize(n);
    const cv::Size size = next[0].size();
    const float b = static_cast<float>(p_.border);
    for (std::size_t i = 0; i < n; ++i) {
      to[i] = Eigen::Vector2f(p1[i].x, p1[i].y);
      const bool inside = p1[i].x >= b && p1[i].y >= b && p1[i].x < size.width - b && p1[i].y < size.height - b;
      const float fb = std::hypot(back[i].x - p0[i].x, back[i].y - p0[i].y);
      ok[i] = st1[i] && st2[i] && inside && fb <= p_.max_forward_backward;
    }
  }

 private:
  Params p_;
};

static_assert(PreparedTracker<PyramidalKlt>);

}  // namespace efio::features
