#pragma once
// Dynamic (in-motion) visual-inertial initialisation, after Martinelli's closed form
// (IJCV 2014) in the linear form of Kaiser et al. (RA-L 2017): with the rotations from the
// gyroscope, every bearing of a tracked point gives two equations that are linear in the
// point, the velocity at the first frame and gravity, since the camera centres follow
// from them and the preintegrated accelerometer. No visual structure-from-motion, no scale
// factor: the IMU's metres are in the equations. The points are eliminated (Schur
// complement), leaving a 6×6 system; gravity's magnitude is then a check of the solution
// (too little parallax or acceleration shows as a wrong |g| or an uncertain velocity),
// and it is fixed at its known value for the final velocity.
//
// It waits (and says why) while the tracks are too short, the parallax too small, the
// velocity unobservable (constant velocity: the scale is free) or the solution
// inconsistent. The gyroscope bias is taken as given (zero, or a previous estimate):
// over half a second the rotation it adds looks like a sideways velocity (exactly so in
// front of a plane), and refining it here with the rest gave 0.02-0.16 rad/s for a true
// 0 on the suite's starts. The sliding window estimates it, from a prior of
// `gyro_bias_sigma` (the Initializer's gyroBiasSigma()).
#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "efio/camera/rig.hpp"
#include "efio/core/imu_sample.hpp"
#include "efio/core/se3.hpp"
#include "efio/core/time.hpp"
#include "efio/imu/noise.hpp"
#include "efio/imu/propagation.hpp"

namespace efio::estimator {

struct DynamicInitParams {
  double min_duration = 0.5;      ///< s of tracks before a first attempt
  double max_duration = 1.5;      ///< s; older frames are dropped
  /// Points with enough parallax, per camera (the rig's index: events, frames); with both
  /// cameras their shares add up (10 event points and 4 frame points are enough). The
  /// frames' corners are 2.5x more precise (bearing_sigma), and sparse scenes give them
  /// few: 3-11 at a time on the shapes scene, where the event frames have 30-50.
  std::array<std::size_t, 2> min_points = {20, 8};
  std::size_t min_views = 4;      ///< frames a point is seen in
  double min_parallax = 0.03;     ///< rad, rotation removed, between a point's first and last bearing
  /// m/s², RMS of the specific force about its mean (rotation removed) over the window:
  /// hand-held motion gives 0.5-3; a constant velocity 0 (the scale is then free)
  double min_excitation = 0.25;
  double max_gravity_error = 0.02;   ///< relative error of the solved |g|
  double max_velocity_sigma = 0.05;  ///< m/s, the velocity's standard deviation from the bearings' noise
  /// rad, a tracked bearing's noise per camera (the rig's index: events, frames). Event
  /// frames before initialisation are rendered with the rotation only, so their corners
  /// smear along the translation (about 1 px at f = 200); the frames' corners do not.
  std::array<double, 2> bearing_sigma = {0.005, 0.002};
  double max_rms_sigmas = 1.5;       ///< RMS bearing error of the solution, in bearing_sigma
  /// The velocity's uncertainty takes the bearings' noise as the linear solution's
  /// residuals measure it, but never below this fraction of bearing_sigma
  double min_noise_scale = 0.5;
  /// rad/s: the gyroscope bias is not estimated in motion (over half a second a bias
  /// turns the bearings as a sideways velocity does, in front of a plane exactly), so the
  /// sliding window starts with this looser prior on it than after a still start
  double gyro_bias_sigma = 0.01;
  double gravity = imu::kGravity;        ///< m/s²
};

class DynamicInitializer {
 public:
  enum class Status {
    Collecting,   ///< not enough frames yet
    Waiting,      ///< an attempt failed: reason() says why; it tries again on later frames
    Initialized,  ///< state() and landmarks() are valid
  };
  /// One bearing of a tracked point: a unit vector in the frame of camera `camera` (the
  /// rig's index: the event camera or the standard camera).
  struct Bearing {
    std::uint64_t id;
    Eigen::Vector3d f;
    std::size_t camera = 0;
    /// s: the translation the bearing shows is this long before the frame (an event frame
    /// rendered with the rotation only: about half its window)
    double lag = 0;
  };

  /// `T_B_C`: the rig's cameras in the body (IMU) frame, by index.
  DynamicInitializer(const camera::ImuNoise& noise, std::array<SE3, 2> T_B_C, DynamicInitParams params = {},
                     imu::Bias bias = {});

  /// Feeds one frame at `t`: the IMU samples since the previous frame (their first may be
  /// the previous frame's boundary sample, the last must reach t) and the bearings seen in it.
  Status addFrame(Timestamp t, std::span<const ImuSample> imu, std::vector<Bearing> bearings);
  /// Forgets everything (after a gap in the data).
  void reset();

  Status status() const { return status_; }
  const std::string& reason() const { return reason_; }
  /// The state at the last frame: W has gravity along −z and the first frame's heading.
  const imu::NavState& state() const { return state_; }
  /// The points, in W.
  const std::map<std::uint64_t, Eigen::Vector3d>& landmarks() const { return landmarks_; }
  /// The body's pose at each frame of the solution, by frame time, in W.
  const std::map<Timestamp, SE3>& poses() const { return poses_; }
  /// The bearings' noise the last attempt's linear solution measured, in bearing_sigma
  /// (0 before an attempt got that far).
  double measuredNoise() const { return measured_noise_; }

 private:
  struct Frame {
    Timestamp t;
    std::vector<Bearing> bearings;
  };
  // The preintegration from the first frame to each frame: R_B0_Bk, Δv, Δp, Δt.
  struct Delta {
    SO3 R;
    Eigen::Vector3d v, p;
    double dt;
  };
  /// The preintegration from the first frame to each frame, and the excitation: the RMS
  /// variation of the specific force with the rotation removed (m/s²).
  std::vector<Delta> integrate(double& excitation) const;
  bool solve();

  camera::ImuNoise noise_;
  std::array<SE3, 2> T_B_C_;
  DynamicInitParams p_;
  imu::Bias bias_;
  std::deque<Frame> frames_;
  std::vector<ImuSample> imu_;  // from the first frame on
  Status status_ = Status::Collecting;
  std::string reason_ = "collecting tracks for the dynamic initialisation";
  imu::NavState state_;
  std::map<std::uint64_t, Eigen::Vector3d> landmarks_;
  std::map<Timestamp, SE3> poses_;
  double measured_noise_ = 0;
};

}  // namespace efio::estimator

#include "efio/estimator/detail/dynamic_init_impl.hpp"
