#pragma once
// Initialisation as a policy of the Config: how the estimator gets its first state (and
// its state after a restart). Three ship:
//   StaticInit           waits for a still second (the paper's: roll, pitch, gyro bias);
//   DynamicInit          initialises in motion from ~0.5 s of tracks (DynamicInitializer);
//   StaticOrDynamicInit  the default: whichever succeeds first, the still start preferred
//                        while the IMU says the sensor is still.
// Before it succeeds, an initialiser that `needs_tracks` gets the bearings of the tracks
// that the frontends follow at rotation-only poses (the gyroscope's; position zero). One
// that also has `landmarks()` and `poses()` (by frame time) hands the tracks it solved to
// the estimator, which keeps them instead of starting the frontends over. `restart()` starts
// one over after the estimate was given up (an IMU gap, a kidnap): it may be quicker there,
// as nothing is gained by waiting. One that has `gyroBiasSigma()` says how well its state's
// gyro bias is known (rad/s; 0: as well as the backend's prior assumes, after a still start).
#include <concepts>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "efio/camera/rig.hpp"
#include "efio/estimator/dynamic_init.hpp"
#include "efio/imu/static_init.hpp"

namespace efio::estimator {

enum class InitStatus { Waiting, Initialized };

/// What an initialiser is fed per frame.
struct InitFrame {
  Timestamp t = 0;
  std::span<const ImuSample> imu;                   ///< since the previous frame
  std::vector<DynamicInitializer::Bearing> bearings;  ///< when the initialiser needs tracks
};

struct InitParams {
  imu::StaticInitParams still{};
  /// Still time needed after a restart: the first start waits a full `still.window` (a
  /// camera put down for a moment is not yet still), a restart wants the estimate back.
  Duration still_restart_window = milliseconds(500);
  /// Before the first state, the event frames whose tracks an initialiser in motion uses
  /// are rendered with the gyroscope's rotation only, so the unknown translation smears
  /// every corner by its image motion over the window (1 m/s at 1.5 m: 1.1 px per 8 ms),
  /// and the corners are tracked along the smear. They are rendered from the last
  /// `event_span` of the window only (0: the whole window). Against the true poses, the
  /// median track's RMS bearing error fell from 0.009-0.011 to 0.002 rad on efio_sim's
  /// shapes (15 000-event windows of 25-50 ms) and from 0.007 to 0.002 rad on its poster
  /// (docs/initialisation.md). A scene too dark for `min_window_events` in that span has
  /// no event frame until the first state.
  Duration event_span = milliseconds(8);
  DynamicInitParams dynamic{};
};

template <class I>
concept Initializer = std::constructible_from<I, const camera::Rig&, const InitParams&> &&
                      requires(I i, const I ci, const InitFrame& f) {
                        { I::needs_tracks } -> std::convertible_to<bool>;
                        { i.add(f) } -> std::same_as<InitStatus>;
                        { ci.state() } -> std::convertible_to<imu::NavState>;  ///< at f.t of the last add
                        { ci.reason() } -> std::convertible_to<std::string>;
                        i.reset();
                        i.restart();
                      };

/// The paper's static initialisation; a still interval that ends too soon starts it over.
class StaticInit {
 public:
  static constexpr bool needs_tracks = false;
  StaticInit(const camera::Rig& rig, const InitParams& p)
      : noise_(rig.imu), p_(p.still), restart_window_(p.still_restart_window), active_(p_), init_(noise_, active_) {}
  InitStatus add(const InitFrame& f) {
    const auto status = init_.add(f.imu);
    reason_ = init_.reason();
    if (status == imu::StaticInitializer::Status::Initialized) {
      state_ = init_.state();
      state_.t = f.t;  // still: the state holds up to the frame's time
      return InitStatus::Initialized;
    }
    if (status == imu::StaticInitializer::Status::Moving || status == imu::StaticInitializer::Status::StaticIntervalTooShort)
      init_ = imu::StaticInitializer(noise_, active_);  // wait for the next still interval
    return InitStatus::Waiting;
  }
  const imu::NavState& state() const { return state_; }
  const std::string& reason() const { return reason_; }
  void reset() { init_ = imu::StaticInitializer(noise_, active_ = p_); }
  void restart() {
    active_ = p_;
    active_.window = restart_window_;
    init_ = imu::StaticInitializer(noise_, active_);
  }

 private:
  camera::ImuNoise noise_;
  imu::StaticInitParams p_;
  Duration restart_window_;
  imu::StaticInitParams active_;  // p_, or with the restart window
  imu::StaticInitializer init_;
  imu::NavState state_;
  std::string reason_ = "collecting still data";
};

/// In motion, from the tracks and the IMU.
class DynamicInit {
 public:
  static constexpr bool needs_tracks = true;
  DynamicInit(const camera::Rig& rig, const InitParams& p)
      : init_(rig.imu, {rig.camera(camera::kEventCamera).T_B_C, rig.camera(camera::kStandardCamera).T_B_C}, p.dynamic),
        gyro_bias_sigma_(p.dynamic.gyro_bias_sigma) {}
  InitStatus add(const InitFrame& f) {
    return init_.addFrame(f.t, f.imu, f.bearings) == DynamicInitializer::Status::Initialized ? InitStatus::Initialized
                                                                                            : InitStatus::Waiting;
  }
  const imu::NavState& state() const { return init_.state(); }
  const std::string& reason() const { return init_.reason(); }
  const std::map<std::uint64_t, Eigen::Vector3d>& landmarks() const { return init_.landmarks(); }
  const std::map<Timestamp, SE3>& poses() const { return init_.poses(); }
  /// The gyro bias is taken as given, not measured (DynamicInitParams::gyro_bias_sigma).
  double gyroBiasSigma() const { return gyro_bias_sigma_; }
  void reset() { init_.reset(); }
  void restart() { init_.reset(); }

 private:
  DynamicInitializer init_;
  double gyro_bias_sigma_;
};

/// Both: a still start initialises statically (it measures the gyro bias), a moving one
/// dynamically.
class StaticOrDynamicInit {
 public:
  static constexpr bool needs_tracks = true;
  StaticOrDynamicInit(const camera::Rig& rig, const InitParams& p) : still_(rig, p), moving_(rig, p) {}
  InitStatus add(const InitFrame& f) {
    if (still_.add(f) == InitStatus::Initialized) {
      state_ = still_.state();
      reason_ = still_.reason();
      gyro_bias_sigma_ = 0;  // measured while still
      moving_.reset();  // its landmarks and poses are not the state's
      return InitStatus::Initialized;
    }
    if (moving_.add(f) == InitStatus::Initialized) {
      state_ = moving_.state();
      reason_ = moving_.reason();
      gyro_bias_sigma_ = moving_.gyroBiasSigma();
      return InitStatus::Initialized;
    }
    reason_ = "static: " + still_.reason() + "; dynamic: " + moving_.reason();
    return InitStatus::Waiting;
  }
  const imu::NavState& state() const { return state_; }
  const std::string& reason() const { return reason_; }
  /// Empty after a static initialisation.
  const std::map<std::uint64_t, Eigen::Vector3d>& landmarks() const { return moving_.landmarks(); }
  const std::map<Timestamp, SE3>& poses() const { return moving_.poses(); }
  double gyroBiasSigma() const { return gyro_bias_sigma_; }
  void reset() {
    still_.reset();
    moving_.reset();
  }
  void restart() {
    still_.restart();
    moving_.reset();
  }

 private:
  StaticInit still_;
  DynamicInit moving_;
  imu::NavState state_;
  std::string reason_;
  double gyro_bias_sigma_ = 0;
};

static_assert(Initializer<StaticInit> && Initializer<DynamicInit> && Initializer<StaticOrDynamicInit>);

}  // namespace efio::estimator
