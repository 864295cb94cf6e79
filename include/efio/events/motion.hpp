#pragma once
// The camera motion inside an event window: T_{C(t_ref)}_{C(t)}, mapping points of the
// camera at time t into the camera at the reference time (the frame time t_k).
#include <algorithm>
#include <concepts>
#include <span>

#include "efio/core/error.hpp"
#include "efio/core/event.hpp"
#include "efio/core/se3.hpp"
#include "efio/core/stamped_pose.hpp"
#include "efio/imu/propagation.hpp"

namespace efio::events {

/// A motion model: the relative pose at any time of the window.
template <class M>
concept CameraMotion = requires(const M m, Timestamp t) {
  { m.reference() } -> std::convertible_to<Timestamp>;
  { m.relative(t) } -> std::same_as<SE3>;
};

/// Constant velocity of the camera, expressed in the camera frame: angular rate ω (rad/s)
/// and linear velocity v (m/s). T_ref_t = Exp((t − t_ref) [v; ω]).
class ConstantVelocityMotion {
 public:
  ConstantVelocityMotion(Timestamp t_ref, const Eigen::Vector3d& omega, const Eigen::Vector3d& v = Eigen::Vector3d::Zero())
      : t_ref_(t_ref) {
    twist_ << v, omega;
  }
  Timestamp reference() const { return t_ref_; }
  SE3 relative(Timestamp t) const { return SE3::exp(nsToSeconds(t - t_ref_) * twist_); }

 private:
  Timestamp t_ref_;
  Vector6d twist_;
};

/// The motion integrated from the IMU over the window (imu::WindowMotion of the body),
/// moved to a camera with extrinsics T_B_C: T_Cref_Ct = T_C_B T_Bref_Bt T_B_C.
class ImuCameraMotion {
 public:
  ImuCameraMotion(const imu::WindowMotion& body, const SE3& T_B_C, Timestamp t_ref)
      : body_(body), T_B_C_(T_B_C), T_C_B_(T_B_C.inverse()), t_ref_(t_ref), T_Bref_W_(body.poseAt(t_ref).inverse()) {}
  Timestamp reference() const { return t_ref_; }
  SE3 relative(Timestamp t) const { return T_C_B_ * (T_Bref_W_ * body_.poseAt(t)) * T_B_C_; }

 private:
  const imu::WindowMotion& body_;
  SE3 T_B_C_, T_C_B_;
  Timestamp t_ref_;
  SE3 T_Bref_W_;
};

/// The motion read off a trajectory of camera poses T_W_C (e.g. a dataset's ground truth),
/// interpolated in SE(3) between its samples and clamped at its ends.
class TrajectoryMotion {
 public:
  TrajectoryMotion(const Trajectory& T_W_C, Timestamp t_ref) : trajectory_(T_W_C), t_ref_(t_ref) {
    if (T_W_C.empty()) throw DataError("TrajectoryMotion: empty trajectory");
    T_ref_W_ = poseAt(t_ref).inverse();
  }
  Timestamp reference() const { return t_ref_; }
  SE3 relative(Timestamp t) const { return T_ref_W_ * poseAt(t); }

  SE3 poseAt(Timestamp t) const {
    const auto& tr = trajectory_;
    if (t <= tr.front().t) return tr.front().pose;
    if (t >= tr.back().t) return tr.back().pose;
    const auto it = std::upper_bound(tr.begin(), tr.end(), t, [](Timestamp x, const StampedPose& p) { return x < p.t; });
    const auto& a = *(it - 1);
    const auto& b = *it;
    return interpolate(a.pose, b.pose, static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t));
  }

 private:
  const Trajectory& trajectory_;
  Timestamp t_ref_;
  SE3 T_ref_W_;
};

static_assert(CameraMotion<ConstantVelocityMotion>);
static_assert(CameraMotion<TrajectoryMotion>);
static_assert(CameraMotion<ImuCameraMotion>);

/// How far the image moves from time t to the reference time under `motion`: the mean
/// displacement (px) of a 3x3 grid of pixels, each seen at the reference time at depth
/// `depth` (m).
template <CameraMotion M, class Camera>
double imageMotion(const M& motion, const Camera& camera, double depth, Timestamp t) {
  const SE3 T_t_ref = motion.relative(t).inverse();
  double sum = 0;
  int n = 0;
  for (int i = 1; i <= 3; ++i)
    for (int j = 1; j <= 3; ++j) {
      const Eigen::Vector2d px(0.25 * i * (camera.width() - 1), 0.25 * j * (camera.height() - 1));
      if (const auto q = camera.project(T_t_ref * (depth * camera.backProject(px)))) sum += (*q - px).norm(), ++n;
    }
  return n > 0 ? sum / n : 0.0;
}

/// The last events of a time-ordered window over which the image moves at most `max_px`
/// before the reference time (found by bisection: the motion grows with the time back).
template <CameraMotion M, class Camera>
std::span<const Event> withinImageMotion(std::span<const Event> events, const M& motion, const Camera& camera, double depth,
                                         double max_px) {
  const auto first = std::partition_point(events.begin(), events.end(), [&](const Event& e) {
    return imageMotion(motion, camera, depth, e.t) > max_px;
  });
  return events.subspan(static_cast<std::size_t>(first - events.begin()));
}

}  // namespace efio::events
