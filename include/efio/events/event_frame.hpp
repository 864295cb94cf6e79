#pragma once
// Motion-compensated event frames (paper eq. 1): every event of a window is warped to the
// frame time with the camera motion and the scene depth, and voted into an image,
//   I_k(x) = Σ δ(x − x'_i),  x'_i = π0(T_{t_k,t_i} (Z(x_i) π0⁻¹(x_i))).
// Two paths:
//  - exact: per event, the SE(3) pose at its timestamp and the full camera model;
//  - fast: undistorted bearings from a table, the warp linearised per small time bucket
//    (pose at the bucket's middle plus its first-order change), the distortion applied in
//    closed form; no allocation after warm-up, no branch on the common path, and the
//    arithmetic in loops the compiler vectorises (x86 and ARM alike).
// Both vote bilinearly into a float image; votes falling outside the image land in a
// one-pixel border that is discarded.
#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "efio/camera/bearing_table.hpp"
#include "efio/core/event.hpp"
#include "efio/events/depth.hpp"
#include "efio/events/motion.hpp"

namespace efio::events {

struct EventFrameParams {
  Duration bucket = microseconds(1000);  ///< fast path: time span of one linearised warp
  bool signed_polarity = false;          ///< vote ±1 by polarity instead of +1 (tracker: +1)
};

class EventFrameRenderer {
 public:
  explicit EventFrameRenderer(const camera::Camera& camera, EventFrameParams params = {})
      : camera_(camera), bearings_(camera), p_(params), w_(camera.width()), h_(camera.height()) {
    if (p_.bucket <= 0) throw ConfigError("EventFrameRenderer: bucket must be positive");
    acc_.assign(static_cast<std::size_t>(w_ + 2) * static_cast<std::size_t>(h_ + 2), 0.0f);
  }

  const camera::Camera& camera() const { return camera_; }
  const EventFrameParams& params() const { return p_; }

  /// Plain accumulation without motion compensation (the baseline).
  void accumulate(std::span<const Event> events, cv::Mat& frame) {
    clear();
    const int stride = w_ + 2;
    for (const Event& e : events) acc_[static_cast<std::size_t>((e.y + 1) * stride + e.x + 1)] += weight(e);
    copyOut(frame);
  }

  /// The fast path.
  template <CameraMotion M>
  void renderFast(std::span<const Event> events, const M& motion, const InverseDepthMap& depth, cv::Mat& frame) {
    clear();
    fastPath(events, motion, depth, [this](const Event& e, std::size_t, float u, float v) { vote(u, v, weight(e)); });
    copyOut(frame);
  }

  /// The exact path: per-event pose and the full camera model.
  template <CameraMotion M>
  void renderExact(std::span<const Event> events, const M& motion, const InverseDepthMap& depth, cv::Mat& frame) {
    clear();
    exactPath(events, motion, depth, [this](const Event& e, std::size_t, float u, float v) { vote(u, v, weight(e)); });
    copyOut(frame);
  }

  /// The warped position x'_i of every event (for comparing the two paths); events that
  /// land behind the camera get NaN.
  template <CameraMotion M>
  std::vector<Eigen::Vector2f> warpedPositions(std::span<const Event> events, const M& motion, const InverseDepthMap& depth,
                                               bool exact) {
    std::vector<Eigen::Vector2f> out(events.size(), Eigen::Vector2f::Constant(NAN));
    auto keep = [&out](const Event&, std::size_t j, float u, float v) {
      if (u > -1e8f) out[j] = Eigen::Vector2f(u, v);
    };
    if (exact) {
      exactPath(events, motion, depth, keep);
    } else {
      fastPath(events, motion, depth, keep);
    }
    return out;
  }

 private:
  float weight(const Event& e) const { return p_.signed_polarity && !e.polarity ? -1.0f : 1.0f; }

  void clear() { std::fill(acc_.begin(), acc_.end(), 0.0f); }

  void copyOut(cv::Mat& frame) const {
    frame.create(h_, w_, CV_32F);
    for (int y = 0; y < h_; ++y)
      std::copy_n(acc_.begin() + static_cast<std::ptrdiff_t>((y + 1) * (w_ + 2) + 1), w_, frame.ptr<float>(y));
  }

  // Bilinear vote at (u, v); coordinates outside [-1, w) x [-1, h) go to the border.
  void vote(float u, float v, float wgt) {
    const bool inside = u >= -1.0f && v >= -1.0f && u < static_cast<float>(w_) && v < static_cast<float>(h_);
    u = inside ? u + 1.0f : 0.0f;  // padded coordinates, >= 0: truncation is floor
    v = inside ? v + 1.0f : 0.0f;
    const std::size_t iu = static_cast<std::size_t>(u), iv = static_cast<std::size_t>(v);
    const float au = u - static_cast<float>(iu), av = v - static_cast<float>(iv);
    const std::size_t stride = static_cast<std::size_t>(w_ + 2);
    const std::size_t i = iv * stride + iu;
    acc_[i] += wgt * (1 - au) * (1 - av);
    acc_[i + 1] += wgt * au * (1 - av);
    acc_[i + stride] += wgt * (1 - au) * av;
    acc_[i + stride + 1] += wgt * au * av;
  }

  // Applies the distortion to normalised coordinates, in closed form.
  template <camera::DistortionType D>
  static void distort(const std::array<float, 5>& k, float& x, float& y) {
    if constexpr (D == camera::DistortionType::RadTan) {
      const float xx = x * x, yy = y * y, xy = x * y, r2 = xx + yy;
      const float radial = 1.0f + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
      const float xd = x * radial + 2.0f * k[2] * xy + k[3] * (r2 + 2.0f * xx);
      y = y * radial + k[2] * (r2 + 2.0f * yy) + 2.0f * k[3] * xy;
      x = xd;
    } else if constexpr (D == camera::DistortionType::Equidistant) {
      const float r = std::sqrt(x * x + y * y);
      const float theta = std::atan(r), t2 = theta * theta;
      const float theta_d = theta * (1.0f + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
      const float s = r > 1e-8f ? theta_d / r : 1.0f;
      x *= s;
      y *= s;
    }
  }

  template <CameraMotion M, class Sink>
  void exactPath(std::span<const Event> events, const M& motion, const InverseDepthMap& depth, Sink&& sink) {
    for (std::size_t j = 0; j < events.size(); ++j) {
      const Event& e = events[j];
      const std::size_t i = bearings_.index(e.x, e.y);
      const double rho = depth.per_pixel ? depth.per_pixel[i] : depth.constant;
      const Eigen::Vector3d p = camera_.backProject(Eigen::Vector2d(e.x, e.y)) / rho;
      const auto px = camera_.project(motion.relative(e.t) * p);
      if (px) {
        sink(e, j, static_cast<float>(px->x()), static_cast<float>(px->y()));
      } else {
        sink(e, j, -1e9f, -1e9f);
      }
    }
  }

  template <CameraMotion M, class Sink>
  void fastPath(std::span<const Event> events, const M& motion, const InverseDepthMap& depth, Sink&& sink) {
    if (events.empty()) return;
    switch (camera_.distortion().type) {
      case camera::DistortionType::None: fastPathFor<camera::DistortionType::None>(events, motion, depth, sink); break;
      case camera::DistortionType::RadTan: fastPathFor<camera::DistortionType::RadTan>(events, motion, depth, sink); break;
      case camera::DistortionType::Equidistant: fastPathFor<camera::DistortionType::Equidistant>(events, motion, depth, sink); break;
    }
  }

  template <camera::DistortionType D, CameraMotion M, class Sink>
  void fastPathFor(std::span<const Event> events, const M& motion, const InverseDepthMap& depth, Sink& sink) {
    const auto& dk = camera_.distortion().k;
    const std::array<float, 5> k = {static_cast<float>(dk[0]), static_cast<float>(dk[1]), static_cast<float>(dk[2]),
                                    static_cast<float>(dk[3]), static_cast<float>(dk[4])};
    const float fx = static_cast<float>(camera_.fx()), fy = static_cast<float>(camera_.fy());
    const float cx = static_cast<float>(camera_.cx()), cy = static_cast<float>(camera_.cy());
    const float* bx = bearings_.bx();
    const float* by = bearings_.by();
    const Duration bucket = p_.bucket;
    std::size_t begin = 0;
    while (begin < events.size()) {
      // One bucket: events in [t0, t0 + bucket).
      const Timestamp t0 = events[begin].t;
      std::size_t end = begin;
      while (end < events.size() && events[end].t < t0 + bucket) ++end;
      // The warp at the bucket's middle and its rate of change (chord of the bucket):
      // p(t) = (R + Δt·dR) b + ρ (t_m + Δt·dt), Δt = t − t_mid (s).
      const Timestamp t_mid = t0 + bucket / 2;
      const SE3 T0 = motion.relative(t0), T1 = motion.relative(t0 + bucket), Tm = motion.relative(t_mid);
      const double inv_span = 1.0 / nsToSeconds(bucket);
      const Eigen::Matrix3f R = Tm.rotationMatrix().cast<float>();
      const Eigen::Matrix3f dR = ((T1.rotationMatrix() - T0.rotationMatrix()) * inv_span).cast<float>();
      const Eigen::Vector3f t = Tm.translation().cast<float>();
      const Eigen::Vector3f dt = ((T1.translation() - T0.translation()) * inv_span).cast<float>();
      const std::size_t n = end - begin;
      u_.resize(std::max(u_.size(), n));
      v_.resize(std::max(v_.size(), n));
      const Event* ev = events.data() + begin;
      for (std::size_t j = 0; j < n; ++j) {  // vectorisable: no branches, no calls
        const std::size_t i = static_cast<std::size_t>(ev[j].y) * static_cast<std::size_t>(w_) + ev[j].x;
        const float rho = depth.per_pixel ? depth.per_pixel[i] : depth.constant;
        const float s = static_cast<float>(nsToSeconds(ev[j].t - t_mid));
        const float b0 = bx[i], b1 = by[i];
        const float px = (R(0, 0) + s * dR(0, 0)) * b0 + (R(0, 1) + s * dR(0, 1)) * b1 + (R(0, 2) + s * dR(0, 2)) + rho * (t.x() + s * dt.x());
        const float py = (R(1, 0) + s * dR(1, 0)) * b0 + (R(1, 1) + s * dR(1, 1)) * b1 + (R(1, 2) + s * dR(1, 2)) + rho * (t.y() + s * dt.y());
        const float pz = (R(2, 0) + s * dR(2, 0)) * b0 + (R(2, 1) + s * dR(2, 1)) * b1 + (R(2, 2) + s * dR(2, 2)) + rho * (t.z() + s * dt.z());
        const bool front = pz > 1e-6f;
        const float iz = 1.0f / (front ? pz : 1.0f);
        float x = px * iz, y = py * iz;
        distort<D>(k, x, y);
        u_[j] = front ? fx * x + cx : -1e9f;  // behind the camera: dropped by vote()
        v_[j] = front ? fy * y + cy : -1e9f;
      }
      for (std::size_t j = 0; j < n; ++j) sink(ev[j], begin + j, u_[j], v_[j]);
      begin = end;
    }
  }

  camera::Camera camera_;
  camera::BearingTable bearings_;
  EventFrameParams p_;
  int w_, h_;
  std::vector<float> acc_;     // (w + 2) x (h + 2), with a one-pixel border for stray votes
  std::vector<float> u_, v_;   // warped coordinates of one bucket
};

/// An 8-bit image for the tracker. Fixed scale (the original's): `white_events` events make
/// a white pixel. Adaptive: the 99th percentile of the non-zero pixels is white.
inline void toImage8(const cv::Mat& frame, cv::Mat& out, float white_events = 4.0f, bool adaptive = false) {
  float white = white_events;
  if (adaptive) {
    std::vector<float> values;
    for (int y = 0; y < frame.rows; ++y)
      for (const float* p = frame.ptr<float>(y); p != frame.ptr<float>(y) + frame.cols; ++p)
        if (*p > 0.0f) values.push_back(*p);
    if (!values.empty()) {
      const auto q = values.begin() + static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(values.size() - 1));
      std::nth_element(values.begin(), q, values.end());
      white = std::max(1.0f, *q);
    }
  }
  frame.convertTo(out, CV_8U, 255.0 / white);  // saturates at 255, negatives at 0
}

/// Sharpness of an event frame: the variance of its pixel values (the contrast that motion
/// compensation maximises; Gallego et al., CVPR 2018), after a Gaussian blur of σ = 1 px so
/// that bilinear votes at fractional positions are not penalised against integer ones.
inline double sharpness(const cv::Mat& frame) {
  cv::Mat smooth;
  cv::GaussianBlur(frame, smooth, cv::Size(0, 0), 1.0);
  cv::Scalar mean, stddev;
  cv::meanStdDev(smooth, mean, stddev);
  return stddev[0] * stddev[0];
}

}  // namespace efio::events
