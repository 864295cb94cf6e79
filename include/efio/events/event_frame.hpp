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
#include <bit>
#include <cstdint>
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
  Duration bucket = microseconds(2000);  ///< fast path: time span of one linearised warp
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
      const double rho = depth.at(i);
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
      const std::size_t end = static_cast<std::size_t>(
          std::lower_bound(events.begin() + static_cast<std::ptrdiff_t>(begin), events.end(), t0 + bucket,
                           [](const Event& e, Timestamp t) { return e.t < t; }) -
          events.begin());
      // The warp at the bucket's middle and its rate of change (chord of the bucket):
      // p(t) = (R + Δt·dR) b + ρ (t_m + Δt·dt), Δt = t − t_mid (s). The chord ends at the
      // bucket's last event, so it never reaches past the motion's window.
      const Timestamp t1 = events[end - 1].t;
      const Timestamp t_mid = t0 + (t1 - t0) / 2;
      const SE3 T0 = motion.relative(t0);
      const SE3 T1 = t1 == t0 ? T0 : motion.relative(t1), Tm = t1 == t0 ? T0 : motion.relative(t_mid);
      const double inv_span = t1 > t0 ? 1.0 / nsToSeconds(t1 - t0) : 0.0;
      const Eigen::Matrix3f R = Tm.rotationMatrix().cast<float>();
      const Eigen::Matrix3f dR = ((T1.rotationMatrix() - T0.rotationMatrix()) * inv_span).cast<float>();
      const Eigen::Vector3f t = Tm.translation().cast<float>();
      const Eigen::Vector3f dt = ((T1.translation() - T0.translation()) * inv_span).cast<float>();
      const std::size_t n = end - begin;
      for (auto* buf : {&u_, &v_, &b0_, &b1_, &rho_, &s_}) buf->resize(std::max(buf->size(), n));
      const Event* ev = events.data() + begin;
      // Pass 1, the gathers: bearing, inverse depth and time offset of each event.
      for (std::size_t j = 0; j < n; ++j) {
        const std::size_t i = static_cast<std::size_t>(ev[j].y) * static_cast<std::size_t>(w_) + ev[j].x;
        b0_[j] = bx[i];
        b1_[j] = by[i];
        rho_[j] = depth.at(i);
        s_[j] = static_cast<float>(ev[j].t - t_mid) * 1e-9f;
      }
      // Pass 2, pure arithmetic on contiguous arrays (vectorised):
      // p = P0 + s P1 with P0 = R b + ρ t and P1 = dR b + ρ dt, b = (bx, by, 1).
      const float r00 = R(0, 0), r01 = R(0, 1), r02 = R(0, 2), r10 = R(1, 0), r11 = R(1, 1), r12 = R(1, 2);
      const float r20 = R(2, 0), r21 = R(2, 1), r22 = R(2, 2);
      const float d00 = dR(0, 0), d01 = dR(0, 1), d02 = dR(0, 2), d10 = dR(1, 0), d11 = dR(1, 1), d12 = dR(1, 2);
      const float d20 = dR(2, 0), d21 = dR(2, 1), d22 = dR(2, 2);
      const float tx = t.x(), ty = t.y(), tz = t.z(), vx = dt.x(), vy = dt.y(), vz = dt.z();
      const float* __restrict B0 = b0_.data();
      const float* __restrict B1 = b1_.data();
      const float* __restrict RHO = rho_.data();
      const float* __restrict S = s_.data();
      float* __restrict U = u_.data();
      float* __restrict V = v_.data();
      for (std::size_t j = 0; j < n; ++j) {
        const float b0 = B0[j], b1 = B1[j], rho = RHO[j], sj = S[j];
        const float px = (r00 * b0 + r01 * b1 + r02 + rho * tx) + sj * (d00 * b0 + d01 * b1 + d02 + rho * vx);
        const float py = (r10 * b0 + r11 * b1 + r12 + rho * ty) + sj * (d10 * b0 + d11 * b1 + d12 + rho * vy);
        const float pz = (r20 * b0 + r21 * b1 + r22 + rho * tz) + sj * (d20 * b0 + d21 * b1 + d22 + rho * vz);
        // No float compare or select: under the default -ftrapping-math GCC does not
        // vectorise a loop mixing them with divisions. The sign bit of pz − ε gives the
        // mask m (1 in front of the camera, 0 behind).
        const float m = static_cast<float>(1u - (std::bit_cast<std::uint32_t>(pz - 1e-6f) >> 31));
        const float iz = 1.0f / (pz * m + (1.0f - m));
        float x = px * iz, y = py * iz;
        distort<D>(k, x, y);
        U[j] = (fx * x + cx) * m - 1e9f * (1.0f - m);  // behind the camera: dropped by vote()
        V[j] = (fy * y + cy) * m - 1e9f * (1.0f - m);
      }
      // Pass 3, the votes.
      for (std::size_t j = 0; j < n; ++j) sink(ev[j], begin + j, u_[j], v_[j]);
      begin = end;
    }
  }

  camera::Camera camera_;
  camera::BearingTable bearings_;
  EventFrameParams p_;
  int w_, h_;
  std::vector<float> acc_;     // (w + 2) x (h + 2), with a one-pixel border for stray votes
  std::vector<float> u_, v_;                // warped coordinates of one bucket
  std::vector<float> b0_, b1_, rho_, s_;    // its events' bearings, inverse depths, times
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
