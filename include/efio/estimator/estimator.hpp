#pragma once
// Estimator<Config>: the whole pipeline of the paper for one bundle of measurements at a
// time (a standard frame, or a tick, with the events and IMU samples since the last):
//   static initialisation → IMU prediction → motion-compensated event frame (events) →
//   feature tracking on each sensor → keyframe selection → sliding-window optimisation.
// The optimisation needs no switching between sensors: each sensor adds what it tracks,
// so black or blurred frames leave the events to carry the estimate, and the other way
// round when hovering. A diverging estimate (non-finite, absurd velocity or biases) is
// reset from the IMU prediction and reported, never output.
//
// With `backend_thread` the optimisation of frame k runs on its own thread while frame
// k+1 is tracked (as the original does on the quadrotor); outputs then come one frame
// later. Either way the output is deterministic: the threads meet at fixed points.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "efio/backend/sliding_window.hpp"
#include "efio/camera/rig.hpp"
#include "efio/core/event_buffer.hpp"
#include "efio/core/median.hpp"
#include "efio/core/synchronizer.hpp"
#include "efio/estimator/config.hpp"
#include "efio/estimator/frontend_defaults.hpp"
#include "efio/estimator/sensor_health.hpp"
#include "efio/events/event_frame.hpp"
#include "efio/events/motion.hpp"
#include "efio/features/frontend.hpp"
#include "efio/imu/static_init.hpp"

namespace efio::estimator {

/// Every parameter of an estimator. The policies' own parameters come from the Config.
template <Config C>
struct Params {
  typename C::Window::Params window{};
  typename C::Depth::Params depth{};
  typename C::Detector::Params detector{};
  typename C::Tracker::Params tracker{};
  typename C::Backend::Params backend{};
  events::EventFrameParams event_frame{};
  float event_frame_white = 4.0f;      ///< events per white pixel of the tracked image
  std::size_t min_window_events = 500;  ///< fewer events: no event frame
  /// A window of the lights going out or on: no event frame then, and later windows start
  /// after it (their tracks continue from before it).
  events::BrightnessStepDetector::Params brightness_step{};
  /// After the light went down (a step of OFF events) and until it comes up again, the
  /// window holds no event from before the image moved this many pixels (the IMU's motion
  /// over the window at the scene's depth; 0: no bound). A real pixel slows down in the
  /// dark: its events come tens of milliseconds late and smeared, and N of them reach far
  /// back (efio_sim --bandwidth 300: 50-90 ms on the shapes against 25-40 ms in the light).
  /// A bound in time would also cut the windows of a slow motion, which are long because
  /// little moved (a turnaround in the dark: 100-160 ms), and end their tracks.
  double dark_max_flow = 6;
  features::FrontendParams frontend = estimatorFrontendDefaults();
  features::KeyframeSelector::Params keyframes{};
  InitParams init{};  ///< still and in-motion initialisation (Config::Initializer)
  events::EventRateGate::Params still_events{};  ///< the paper's no-motion detector
  /// Barely moving (a hover): the median track motion of the main sensor's frontend over
  /// the last `hold_frames` frames, rotation removed, below `hold_px`. The backend then
  /// holds the position near where it was then (a robust prior, MotionHint::hold). Over
  /// half a second a hovering camera goes nowhere, while one slow frame of a moving camera
  /// (a turnaround) is followed by large motion. The hold ends as soon as the tracks have
  /// moved `hold_px` since it began (or over the last `hold_release_frames`, beyond which
  /// the gyro's drift fakes motion), however slowly: a slow motion is not a hover.
  double hold_px = 1.5;
  std::size_t hold_frames = 12;
  std::size_t hold_release_frames = 36;
  /// A hold begins only in a window with fewer landmarks than this. A hover has no
  /// parallax and so no landmarks; tracks that barely move in a window its landmarks hold
  /// are a slow turnaround, or a motion along the view, and a hold there pulls the
  /// estimate back (hover-move-boxes, 3 seeds: 2.8 -> 1.9 cm after the move).
  std::size_t hold_max_landmarks = 20;
  /// The hover test needs this many tracks followed over its frames (fewer: it cannot
  /// tell). Frames of a low-texture scene keep 4-9 corners (the shapes), and with 10
  /// needed F+I never held there: 0.7 m off after 7 s of hover, 3 m after 12 s.
  std::size_t hold_min_tracks = 5;
  SensorHealthParams health{};  ///< usable area, agreement, weights, the lost verdict
  double max_speed = 30.0;       ///< m/s; beyond it the estimate is reset
  /// An IMU gap longer than this (a dropout, or every stream pausing) ends the estimate;
  /// when the IMU is back the Initializer starts a new gauge (in motion if need be).
  Duration max_imu_gap = milliseconds(100);
  /// Judged lost again this soon after a restart from the last healthy estimate: that
  /// restart did not hold (a kidnap, say), and the Initializer starts a new gauge.
  Duration relost_window = milliseconds(2000);
  double max_gyro_bias = 0.5;    ///< rad/s
  double max_acc_bias = 2.0;     ///< m/s²
  bool backend_thread = false;
  /// E+F+I: the frames' frontend runs on a thread of its own while the events' runs on the
  /// caller's. They share nothing, so the output is the same as on one thread.
  bool parallel_frontends = false;
  bool output_landmarks = false;  ///< copy the landmark cloud into every output
};

enum class TrackingStatus {
  Tracking,       ///< the optimised estimate
  /// The first estimate of a new gauge (Output::gauge): the Initializer started over after
  /// an IMU gap, a diverged optimisation or a loss the last healthy estimate did not cure.
  Reinitialized,
  /// The estimate was judged lost here (the IMU and the tracks could not be reconciled, or
  /// the optimisation diverged). The pose reported is the best guess: the last healthy
  /// estimate carried forward by the IMU, which the estimate restarts from; when lost again
  /// within relost_window (or diverged), the Initializer starts a new gauge instead.
  Lost,
  /// No sensor has constrained the estimate for longer than health.max_blind_frames (black
  /// or saturated frames, no events): the IMU alone carries it, and it drifts.
  ImuOnly,
};

inline const char* toString(TrackingStatus s) {
  switch (s) {
    case TrackingStatus::Tracking: return "tracking";
    case TrackingStatus::Reinitialized: return "reinitialized";
    case TrackingStatus::Lost: return "lost";
    case TrackingStatus::ImuOnly: return "imu-only";
  }
  return "?";
}

/// Mean wall time per stage, seconds.
struct StageTimes {
  double event_frame = 0, events_frontend = 0, frames_frontend = 0, backend = 0;
  StageTimes& operator+=(const StageTimes& o) {
    event_frame += o.event_frame;
    events_frontend += o.events_frontend;
    frames_frontend += o.frames_frontend;
    backend += o.backend;
    return *this;
  }
};

/// The estimate at one frame.
struct Output {
  std::size_t index = 0;  ///< the bundle's index
  Timestamp t = 0;
  TrackingStatus status = TrackingStatus::Tracking;
  /// 0 from the first initialisation, +1 at each re-initialisation. A new gauge starts at
  /// the last estimate's position and heading, but nothing links it to the old one: poses
  /// of different gauges are not comparable (eval::EvalParams::new_gauges aligns each).
  std::size_t gauge = 0;
  SE3 T_W_C;  ///< the standard camera, or the event camera without frames
  SE3 T_W_B;
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  imu::Bias bias;
  std::vector<Eigen::Vector3d> landmarks;  ///< when Params::output_landmarks
  std::size_t tracks_events = 0, tracks_frames = 0, landmarks_in_window = 0;
  bool still = false;  ///< the zero-velocity prior was applied
  bool hold = false;   ///< the position-hold prior was applied (a hover)
  double hover_px = std::nan("");  ///< the hover test's median track motion, rotation removed (px)
  bool keyframe = false;
  /// Per sensor (SensorHealth::kEvents, kFrames): tracks, agreement with the prediction,
  /// weight, residuals; the main sensor; the newest IMU factor's χ²; the event rate (ev/s).
  std::array<SensorState, 2> sensors{};
  int main_sensor = SensorHealth::kFrames;
  double imu_chi2 = -1;
  double event_rate = 0;
  double event_window = std::nan("");  ///< s, the span of the event frame's window (none: NaN)
  bool darker = false;  ///< after the light went down (a brightness step of OFF events)
  StageTimes times;
};

struct Stats {
  std::size_t bundles = 0, outputs = 0, reinitializations = 0, event_frames = 0;
  std::size_t brightness_steps = 0;  ///< event windows not rendered: the lights went out or on
  std::size_t lost = 0;  ///< frames judged lost (each also counts as a re-initialisation)
  std::optional<Timestamp> initialized_at;
  std::string init_message;  ///< why initialisation waits, or how it succeeded
  StageTimes total;
};

template <Config C>
class Estimator {
 public:
  using Config = C;
  using Backend = typename C::Backend;
  using ParamsType = Params<C>;
  using Frontend = features::Frontend<typename C::Detector, typename C::Tracker>;

  Estimator(const camera::Rig& rig, ParamsType params = {})
      : rig_(rig), p_(params), init_(rig, params.init), window_(params.window), depth_(params.depth),
        renderer_(rig.camera(camera::kEventCamera).camera, params.event_frame), gate_(params.still_events),
        step_(params.brightness_step),
        events_(kEventBufferCapacity), health_(params.health) {
    makeFrontends();
  }
  ~Estimator() {
    if (job_.valid()) job_.wait();
  }
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  /// Feeds one bundle (from a Synchronizer); returns the estimates that became final:
  /// this bundle's (single-threaded), or the previous one's (backend thread).
  std::vector<Output> process(const Bundle& b) {
    ++stats_.bundles;
    std::vector<Output> out;
    appendImu(b.imu);
    if constexpr (C::use_events) events_.push(b.events);
    if (state_ && imuHole(b)) {
      // Nothing to integrate across: the estimate ends here, and starts over when the IMU
      // is back.
      if (job_.valid()) out.push_back(collect());
      reinitialize_ = true;
    }
    if (reinitialize_) dropState();
    if (!state_) {
      if (!imuHole(b)) initialize(b);
      else if (gauge_) init_.restart();  // the initialiser's IMU chain is broken too
      else init_.reset();
      if (!state_) return out;
    }
    Work w;
    w.index = b.index;
    w.t = b.t;
    w.restarted = std::exchange(restarted_, false);
    w.gauge = gauge_;
    predict(b, w);
    handed_ = w.predicted;
    if (adopted_ != b.index) track(b, w);  // (the initialisation's tracks are already at this frame)
    judgeTracks(w);
    // The backend of the previous frame must be done before this one enters it.
    if (job_.valid()) out.push_back(collect());
    if (!reinitialize_ && health_.newView(C::use_events, C::use_frames)) {
      // Nothing the estimate knew is in view any more: start over from this frame.
      ++stats_.lost;
      reinitialize_ = true;
    }
    if (reinitialize_) {  // given up at this frame or the previous one: this one starts over
      dropState();
      initialize(b);
      return out;
    }
    if (restart_pending_ && p_.backend_thread) {
      // The previous frame was judged lost after this one was predicted from it: this one
      // starts the new window from the restart state instead, without its old tracks.
      w.predicted = *state_;
      if (const auto samples = imuBetween(state_->t, b.t); samples.size() >= 2)
        w.predicted = imu::predict(*state_, imu::Preintegration(rig_.imu, state_->bias, samples), p_.backend.gravity);
      w.predicted.t = b.t;
      w.preintegration.reset();
      w.reset = true;
      w.tracks.clear();
      fresh_ = false;
    }
    restart_pending_ = false;
    if (p_.backend_thread) {
      job_ = std::async(std::launch::async, [this, w = std::move(w)]() mutable { return optimize(std::move(w)); });
    } else {
      out.push_back(finish(optimize(std::move(w))));
    }
    return out;
  }

  /// The outputs still pending at the end of the data (backend thread).
  std::vector<Output> finish() {
    std::vector<Output> out;
    if (job_.valid()) out.push_back(collect());
    return out;
  }

  const Stats& stats() const { return stats_; }
  const camera::Rig& rig() const { return rig_; }
  const ParamsType& params() const { return p_; }
  /// The frontends (for pictures and diagnostics); null when the config does not use the sensor.
  const Frontend* eventsFrontend() const { return events_frontend_.get(); }
  const Frontend* framesFrontend() const { return frames_frontend_.get(); }
  /// The last event frame rendered (8 bit), for pictures.
  const cv::Mat& lastEventImage() const { return event_image_; }

 private:
  // What one frame carries from tracking to the backend.
  struct Work {
    std::size_t index = 0;
    Timestamp t = 0;
    imu::NavState predicted;
    std::optional<imu::Preintegration> preintegration;
    bool reset = false;  // no IMU link to the previous frame: restart the window here
    double initial_gyro_bias_sigma = 0;  // rad/s, for a window started after an initialisation (0: the backend's)
    bool restarted = false;  // the first frame of a new gauge
    std::size_t gauge = 0;
    bool keyframe = false;
    std::optional<std::size_t> keep_previous;  // the frame before, to be kept as a keyframe
    backend::MotionHint motion;
    /// The persistent tracks for the backend, with their image velocity at each observation.
    struct Track {
      int sensor;
      std::uint64_t id;
      Eigen::Vector3d p_W;
      std::vector<features::Observation> history;
      std::vector<Eigen::Vector2d> velocity;  // px/s
    };
    std::vector<Track> tracks;
    std::size_t tracks_events = 0, tracks_frames = 0;
    std::array<double, 2> sigma_scale{1.0, 1.0};  // per sensor, from SensorHealth
    std::array<SensorState, 2> sensors{};
    int main_sensor = SensorHealth::kFrames;
    double event_rate = 0;
    double event_window = std::nan("");
    bool darker = false;
    double hover_px = std::nan("");
    bool disowned = false;  // SensorHealth::disowned
    StageTimes times;
  };
  struct Result {
    Output output;
    backend::OptimizationReport report;
    std::vector<std::pair<std::size_t, SE3>> poses;  // T_W_B of the window's frames
    std::map<std::uint64_t, Eigen::Vector3d> landmarks;
    imu::NavState state;
    bool diverged = false;  // the window restarted: the frontends' tracks belong to the old one
    bool failed = false;    // the optimisation diverged: the estimate starts over
    bool disowned = false;  // Work::disowned
  };

  // Events kept: enough for any N-event window and the 20 ms of the no-motion detector
  // at well over the DAVIS's sustained rates.
  static constexpr std::size_t kEventBufferCapacity = 1'000'000;

  using Clock = std::chrono::steady_clock;
  static double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

  void makeFrontends() {
    if constexpr (C::use_events)
      events_frontend_ = std::make_unique<Frontend>(rig_.camera(camera::kEventCamera).camera, typename C::Detector(p_.detector),
                                                    typename C::Tracker(p_.tracker), p_.frontend, 0);
    if constexpr (C::use_frames)
      frames_frontend_ = std::make_unique<Frontend>(rig_.camera(camera::kStandardCamera).camera, typename C::Detector(p_.detector),
                                                    typename C::Tracker(p_.tracker), p_.frontend, std::uint64_t{1} << 40);
  }

  void appendImu(const std::vector<ImuSample>& samples) {
    for (const auto& s : samples)
      if (imu_.empty() || s.t > imu_.back().t) imu_.push_back(s);
    while (imu_.size() > 2 && imu_.back().t - imu_.front().t > milliseconds(2000)) imu_.pop_front();
  }

  std::vector<ImuSample> imuBetween(Timestamp t0, Timestamp t1) const {
    std::vector<ImuSample> s;
    for (const auto& x : imu_)
      if (x.t >= t0 && x.t <= t1) s.push_back(x);
    return s;
  }

  // An IMU gap in the bundle: missing, or samples further apart than max_imu_gap.
  bool imuHole(const Bundle& b) const {
    if (b.imu_gap || b.imu.size() < 2) return true;
    for (std::size_t i = 1; i < b.imu.size(); ++i)
      if (b.imu[i].t - b.imu[i - 1].t > p_.max_imu_gap) return true;
    return false;
  }

  // The estimate is given up (an IMU gap, a diverged optimisation, a loss that the last
  // healthy estimate did not cure): the Initializer starts over, in motion if need be, and
  // its state begins a new gauge at the last estimate's position and heading.
  void dropState() {
    if (job_.valid()) job_.wait();  // its result was collected, or is given up with the state
    if (state_ && sane(*state_)) anchor_ = *state_;  // the best guess of where it is
    state_.reset();
    backend_.reset();
    history_.clear();
    healthy_.clear();
    landmarks_.clear();
    init_.restart();
    provisional_.reset();
    provisional_frames_.clear();
    adopted_.reset();
    restartFrontends();
    fresh_ = false;
    restart_pending_ = false;
    reinitialize_ = false;
    restarted_ = true;
    last_lost_.reset();
    ++gauge_;
    ++stats_.reinitializations;
  }

  // The rotation about gravity and the translation that put an initial state at the
  // anchor's position and heading (the identity without an anchor).
  SE3 gaugeFrom(const imu::NavState& initial) const {
    if (!anchor_) return SE3();
    const Eigen::Vector3d up = -p_.backend.gravity.normalized();
    const auto heading = [&](const SO3& R) {  // the body's x axis (or y) in the horizontal plane
      Eigen::Vector3d h = R * Eigen::Vector3d::UnitX();
      if ((h - h.dot(up) * up).norm() < 0.1) h = R * Eigen::Vector3d::UnitY();
      return Eigen::Vector3d(h - h.dot(up) * up).normalized();
    };
    const Eigen::Vector3d from = heading(initial.T_W_B.so3()), to = heading(anchor_->T_W_B.so3());
    const SO3 R = SO3::exp(up * std::atan2(up.dot(from.cross(to)), from.dot(to)));
    return SE3(R, anchor_->T_W_B.translation() - R * initial.T_W_B.translation());
  }

  // New frontends, and the per-track state that referred to the old ones' tracks.
  void restartFrontends() {
    makeFrontends();
    keyframe_px_.clear();
    previous_agreeing_.reset();
    recent_.clear();
    hold_position_.reset();
    released_.reset();
    health_.restart();
  }

  // Feeds the initialiser; an initialiser that needs tracks gets the bearings that the
  // frontends track at rotation-only poses (the gyroscope's, from an arbitrary start).
  void initialize(const Bundle& b) {
    InitFrame f{b.t, b.imu, {}};
    if constexpr (C::Initializer::needs_tracks) f.bearings = provisionalBearings(b);
    const InitStatus status = init_.add(f);
    if (!stats_.initialized_at) stats_.init_message = init_.reason();  // the first initialisation's
    if (status != InitStatus::Initialized) return;
    const imu::NavState initial = init_.state();
    gauge_T_ = gaugeFrom(initial);
    state_ = initial;
    state_->T_W_B = gauge_T_ * initial.T_W_B;
    state_->v_W = gauge_T_.so3() * initial.v_W;
    if (!stats_.initialized_at) stats_.initialized_at = b.t;
    if constexpr (requires { init_.gyroBiasSigma(); }) init_gyro_bias_sigma_ = init_.gyroBiasSigma();
    fresh_ = true;
    provisional_.reset();
    if constexpr (requires { init_.landmarks(); init_.poses(); }) {
      if (!init_.poses().empty()) {
        adoptInitialTracks(b);
        return;
      }
    }
    restartFrontends();  // their tracks were at provisional poses
  }

  // The tracks of an initialisation in motion go on: the frontends' frames get the poses
  // it solved (in W) and its points become their landmarks.
  void adoptInitialTracks(const Bundle& b) {
    const auto rebase = [&](Frontend* f, std::size_t camera) {
      if (!f) return;
      std::map<std::size_t, SE3> T_W_C;
      for (const auto& [t, T_W_B] : init_.poses())
        if (const auto it = provisional_frames_.find(t); it != provisional_frames_.end())
          T_W_C[it->second] = gauge_T_ * T_W_B * rig_.camera(camera).T_B_C;
      f->rebase(T_W_C, landmarks_);
    };
    landmarks_.clear();
    for (const auto& [id, p] : init_.landmarks()) landmarks_[id] = gauge_T_ * p;
    rebase(events_frontend_.get(), camera::kEventCamera);
    rebase(frames_frontend_.get(), camera::kStandardCamera);
    provisional_frames_.clear();
    keyframe_px_.clear();
    previous_agreeing_.reset();
    recent_.clear();
    hold_position_.reset();
    released_.reset();
    health_.restart();
    adopted_ = b.index;
  }

  std::vector<DynamicInitializer::Bearing> provisionalBearings(const Bundle& b) {
    if (!provisional_) {
      provisional_.emplace();
      restartFrontends();
    } else if (b.imu.size() >= 2) {
      const SO3 dR = imu::Preintegration(rig_.imu, {}, b.imu).deltaR();
      provisional_->T_W_B = SE3(provisional_->T_W_B.so3() * dR, Eigen::Vector3d::Zero());
    }
    provisional_->t = b.t;
    provisional_frames_[b.t] = b.index;
    while (provisional_frames_.size() > 100) provisional_frames_.erase(provisional_frames_.begin());
    Work w;
    w.index = b.index;
    w.t = b.t;
    w.predicted = *provisional_;
    state_ = provisional_;  // track() renders the event frame from the state
    track(b, w);  // the tracks only: no keyframe, hover test or backend before the first state
    state_.reset();
    std::vector<DynamicInitializer::Bearing> bearings;
    const auto collect = [&](const Frontend* f, std::size_t camera) {
      if (!f) return;
      for (const auto& t : f->tracks())
        if (!t.history.empty() && t.history.back().frame == b.index)
          bearings.push_back({t.id, f->camera().backProject(t.px.template cast<double>()).normalized(), camera});
    };
    collect(events_frontend_.get(), camera::kEventCamera);
    // Rendered at a standstill, an event frame's corners sit where the translation put them
    // about halfway through its window.
    for (auto& x : bearings) x.lag = 0.5 * event_window_;
    collect(frames_frontend_.get(), camera::kStandardCamera);
    return bearings;
  }

  void predict(const Bundle& b, Work& w) {
    // With the backend busy on the previous frame, start from that frame's time (so every
    // IMU factor spans exactly one frame): the latest refined state carried forward to it.
    imu::NavState s = *state_;
    if (job_.valid() && handed_.t > s.t) {
      const auto gap = imuBetween(s.t, handed_.t);
      if (gap.size() >= 2 && gap.front().t == s.t && gap.back().t == handed_.t)
        s = imu::predict(s, imu::Preintegration(rig_.imu, s.bias, gap), p_.backend.gravity);
      else
        s = handed_;
      s.t = handed_.t;
    }
    if (fresh_) {  // the first frame of a window: the state as it is
      w.predicted = s;
      w.predicted.t = b.t;
      w.reset = true;
      w.initial_gyro_bias_sigma = init_gyro_bias_sigma_;
      init_gyro_bias_sigma_ = 0;  // a later window (after a loss) starts from an estimated bias
      fresh_ = false;
      return;
    }
    const auto samples = imuBetween(s.t, b.t);
    if (b.imu_gap || samples.size() < 2 || samples.front().t > s.t || samples.back().t < b.t) {
      // No IMU across the gap: constant velocity, and the window restarts here.
      w.predicted = s;
      w.predicted.t = b.t;
      w.predicted.T_W_B = SE3(s.T_W_B.so3(), s.T_W_B.translation() + s.v_W * nsToSeconds(b.t - s.t));
      w.reset = true;
      return;
    }
    w.preintegration.emplace(rig_.imu, s.bias, samples);
    w.predicted = imu::predict(s, *w.preintegration);
    w.predicted.t = b.t;
  }

  // The event frame and both frontends, at the predicted poses.
  void track(const Bundle& b, Work& w) {
    const SE3& T_W_B = w.predicted.T_W_B;
    // Before the first state the poses are the gyroscope's rotation alone: no triangulation.
    const auto pose = provisional_ ? features::PoseKnowledge::RotationOnly : features::PoseKnowledge::Full;
    health_.beginFrame();
    // The frames' frontend, here or beside the events' (they share no state; each writes
    // its own sensor's health and its own time).
    const auto trackFrame = [&] {
      if constexpr (C::use_frames) {
        if (b.frame && !b.frame->image.empty()) {
          const auto t0 = Clock::now();
          const SE3 T_W_C = T_W_B * rig_.camera(camera::kStandardCamera).T_B_C;
          // Saturated and near-black parts hold no feature; a frame with hardly anything
          // else is not tracked (its tracks end).
          if (health_.assessFrame(b.frame->image, usable_)) {
            frames_frontend_->process(w.index, b.frame->image, T_W_C, usable_, pose);
            health_.observeTracks(SensorHealth::kFrames, *frames_frontend_, w.index, T_W_C);
          }
          w.times.frames_frontend = since(t0);
        }
      }
    };
    std::future<void> frame_job;
    if (C::use_events && C::use_frames && p_.parallel_frontends) frame_job = std::async(std::launch::async, trackFrame);
    if constexpr (C::use_events) {
      const auto& cam = rig_.camera(camera::kEventCamera);
      const SE3 T_W_C = T_W_B * cam.T_B_C;
      auto t0 = Clock::now();
      auto events = window_.select(events_, b.t);
      // The window starts no earlier than the last part before the first state (rotation
      // only: less smear from the translation), and after the last brightness step.
      std::optional<Timestamp> from;
      if (provisional_ && p_.init.event_span > 0) from = b.t - p_.init.event_span;
      if (step_floor_) from = std::max(from.value_or(*step_floor_ + 1), *step_floor_ + 1);
      if (from)
        events = events.subspan(static_cast<std::size_t>(
            std::lower_bound(events.begin(), events.end(), *from, [](const Event& e, Timestamp t) { return e.t < t; }) - events.begin()));
      if (events.size() >= p_.min_window_events && step_.isStep(events)) {  // not rendered: no motion in it
        step_floor_ = b.t;
        ++stats_.brightness_steps;
        events = {};
      }
      if (events.size() >= p_.min_window_events) {
        // The body motion over the window, from the latest estimate before it.
        imu::NavState from = *state_;
        for (const auto& h : history_)
          if (h.t <= events.front().t) from = h;
        auto samples = imuBetween(from.t, b.t);
        const imu::WindowMotion body = samples.size() >= 2 ? imu::WindowMotion::integrate(from, samples, p_.backend.gravity)
                                                           : imu::WindowMotion::integrate(w.predicted, {}, p_.backend.gravity);
        const events::ImuCameraMotion motion(body, cam.T_B_C, b.t);
        in_view_.clear();
        const SE3 T_C_W = T_W_C.inverse();
        for (const auto& [id, p] : landmarks_) {
          const Eigen::Vector3d q = T_C_W * p;
          if (q.z() <= 0) continue;
          if (const auto px = cam.camera.project(q); px && cam.camera.isInside(*px))
            in_view_.push_back({px->template cast<float>(), static_cast<float>(q.z())});
        }
        depth_.update(in_view_, cam.camera.width(), cam.camera.height());
        const events::InverseDepthMap inverse_depth = depth_.inverseDepth();
        if (p_.dark_max_flow > 0 && step_.darker()) {  // in the dark: the events since the image moved dark_max_flow px
          const auto w_px = static_cast<std::size_t>(cam.camera.width()), h_px = static_cast<std::size_t>(cam.camera.height());
          const double rho = inverse_depth.at(w_px / 2 + w_px * (h_px / 2));  // the scene's depth at the image's centre
          events = events::withinImageMotion(events, motion, cam.camera, 1.0 / std::max(rho, 1e-3), p_.dark_max_flow);
        }
        renderer_.renderFast(events, motion, inverse_depth, event_frame_);
        event_window_ = nsToSeconds(b.t - events.front().t);
        w.event_window = event_window_;
        events::toImage8(event_frame_, event_image_, p_.event_frame_white);
        ++stats_.event_frames;
        w.times.event_frame = since(t0);
        t0 = Clock::now();
        events_frontend_->process(w.index, event_image_, T_W_C, {}, pose);
        health_.observeTracks(SensorHealth::kEvents, *events_frontend_, w.index, T_W_C, event_window_, b.t);
        w.times.events_frontend = since(t0);
      }
      event_rate_ = gate_.rate(events_, b.t);
      w.darker = step_.darker();
      w.motion.still = event_rate_ < gate_.params().min_rate;
    }
    if (frame_job.valid()) frame_job.get();
    else trackFrame();
  }

  // After the frontends: the main sensor, the weights, the hover test, the keyframe, and
  // the persistent tracks for the backend.
  void judgeTracks(Work& w) {
    if (events_frontend_) w.tracks_events = events_frontend_->tracks().size();
    if (frames_frontend_) w.tracks_frames = frames_frontend_->tracks().size();
    main_ = health_.chooseMain(C::use_events, C::use_frames);
    const bool probation = last_lost_ && w.t - *last_lost_ < p_.relost_window;
    w.disowned = health_.disowned(C::use_events, C::use_frames, probation);
    for (int s = 0; s < 2; ++s) {
      w.sensors[static_cast<std::size_t>(s)] = health_.sensor(s);
      w.sigma_scale[static_cast<std::size_t>(s)] = health_.sensor(s).sigma_scale;
    }
    w.main_sensor = main_;
    w.event_rate = event_rate_;
    hold(w);
    w.keyframe = selectKeyframe(mainFrontend()) || w.reset;
    // The last frame to see the scene before the tracks are lost stays as a keyframe.
    const std::size_t agreeing = health_.sensor(SensorHealth::kEvents).agreeing + health_.sensor(SensorHealth::kFrames).agreeing;
    if (previous_agreeing_ && !w.reset &&
        features::KeyframeSelector{p_.keyframes}.keepPrevious(previous_agreeing_->second, agreeing))
      w.keep_previous = previous_agreeing_->first;
    previous_agreeing_ = {w.index, agreeing};
    // The persistent tracks, with their history, for the backend.
    frame_times_.emplace_back(w.index, w.t);
    while (frame_times_.size() > kFrameTimes) frame_times_.pop_front();
    const auto collectTracks = [&](const Frontend* f, int sensor) {
      if (!f) return;
      for (const auto& t : f->tracks())
        if (t.persistent && !t.history.empty() && t.history.back().frame == w.index)
          w.tracks.push_back({sensor, t.id, t.p_W, t.history, imageVelocities(t.history)});
    };
    collectTracks(events_frontend_.get(), 0);
    collectTracks(frames_frontend_.get(), 1);
  }

  // A track's image velocity at each of its observations (px/s): from the observation
  // before (the first: to the one after), zero where the frames' times are gone.
  std::vector<Eigen::Vector2d> imageVelocities(const std::vector<features::Observation>& h) const {
    const auto time = [&](std::size_t frame) -> std::optional<Timestamp> {  // frame_times_ is in index order
      const auto it = std::lower_bound(frame_times_.begin(), frame_times_.end(), frame,
                                       [](const auto& entry, std::size_t f) { return entry.first < f; });
      if (it == frame_times_.end() || it->first != frame) return std::nullopt;
      return it->second;
    };
    std::vector<Eigen::Vector2d> v(h.size(), Eigen::Vector2d::Zero());
    if (h.size() < 2) return v;
    for (std::size_t i = 0; i < h.size(); ++i) {
      const std::size_t a = i == 0 ? 0 : i - 1, b = i == 0 ? 1 : i;
      const auto ta = time(h[a].frame), tb = time(h[b].frame);
      if (ta && tb && *tb > *ta) v[i] = (h[b].px - h[a].px).template cast<double>() / nsToSeconds(*tb - *ta);
    }
    return v;
  }

  // The frontend of the main sensor (SensorHealth::chooseMain), and its camera.
  const Frontend& mainFrontend() const {
    if constexpr (C::use_events && C::use_frames) return main_ == SensorHealth::kEvents ? *events_frontend_ : *frames_frontend_;
    else if constexpr (C::use_frames) return *frames_frontend_;
    else return *events_frontend_;
  }
  std::size_t mainCamera() const { return &mainFrontend() == frames_frontend_.get() ? camera::kStandardCamera : camera::kEventCamera; }

  // The hover test on the main frontend's tracks (a zero-velocity prior would be wrong
  // there: the vibration moves the camera at cm/s). A hold begins when the tracks moved
  // less than hold_px over the last hold_frames frames, at the position of then. It ends
  // when they have moved hold_px since it began, or over the last hold_release_frames
  // when it began longer ago (the gyro's drift would fake motion over longer spans): so
  // nothing drifts while it holds, and a slow motion out of it is let go within hold_px.
  void hold(Work& w) {
    const Frontend& f = mainFrontend();
    const SE3 T_W_C = w.predicted.T_W_B * rig_.camera(mainCamera()).T_B_C;
    recent_.push_back({w.index, w.predicted.T_W_B, &f});
    if (recent_.size() > std::max(p_.hold_frames, p_.hold_release_frames) + 1) recent_.pop_front();
    const auto motionFrom = [&](const Recent& then) {
      if (then.frontend != &f) return 1e9;  // another sensor's tracks then
      return medianMotion(f, then.index, w.index, p_.hold_min_tracks, T_W_C.so3().inverse() * (then.T_W_B * rig_.camera(mainCamera()).T_B_C).so3());
    };
    if (hold_position_) {  // holding: has it moved since the hold began (or recently)?
      const auto then = std::find_if(recent_.begin(), recent_.end(), [&](const Recent& r) {
        return r.index >= hold_start_ && w.index - r.index <= p_.hold_release_frames;
      });
      w.hover_px = then == recent_.end() ? std::nan("") : motionFrom(*then);
      if (then == recent_.end() || !(w.hover_px < p_.hold_px)) {
        hold_position_.reset();
        released_ = w.index;
      }
    } else if (recent_.size() > p_.hold_frames) {
      // A new hold measures from after the last one ended: from before, it would pull the
      // estimate back to where the motion that ended it began.
      const Recent& then = recent_[recent_.size() - 1 - p_.hold_frames];
      w.hover_px = motionFrom(then);
      if ((!released_ || then.index >= *released_) && w.hover_px < p_.hold_px && landmarks_.size() < p_.hold_max_landmarks) {
        hold_position_ = then.T_W_B.translation();
        hold_start_ = then.index;
      }
    }
    w.motion.hold = hold_position_;
  }

  // Median image motion of the tracks from frame `then` to `frame`, after removing the
  // predicted rotation between them (px): what translation moved the features.
  static double medianMotion(const Frontend& f, std::size_t then, std::size_t frame, std::size_t min_tracks, const SO3& R_frame_then) {
    const auto& cam = f.camera();
    std::vector<double> d;
    for (const auto& t : f.tracks()) {
      if (t.history.empty() || t.history.back().frame != frame) continue;
      const auto before = std::find_if(t.history.begin(), t.history.end(), [then](const auto& o) { return o.frame == then; });
      if (before == t.history.end()) continue;
      const auto px = cam.project(R_frame_then * cam.backProject(before->px.template cast<double>()));
      if (px) d.push_back((*px - t.history.back().px.template cast<double>()).norm());
    }
    if (d.size() < min_tracks) return 1e9;  // too few to tell
    return upperMedian(d);
  }

  bool selectKeyframe(const Frontend& f) {
    std::size_t kept = 0;
    std::vector<double> parallax;
    for (const auto& t : f.tracks()) {
      const auto it = keyframe_px_.find(t.id);
      if (it == keyframe_px_.end()) continue;
      ++kept;
      parallax.push_back((t.px - it->second).norm());
    }
    const double median = parallax.empty() ? 0.0 : upperMedian(parallax);
    ++frames_since_keyframe_;
    const bool key = features::KeyframeSelector{p_.keyframes}.isKeyframe(kept, keyframe_px_.size(), median, frames_since_keyframe_);
    if (key) {
      frames_since_keyframe_ = 0;
      keyframe_px_.clear();
      for (const auto& t : f.tracks()) keyframe_px_[t.id] = t.px;
    }
    return key;
  }

  // The backend step (may run on the backend thread: touches only the backend).
  Result optimize(Work w) {
    const auto t0 = Clock::now();
    if (w.reset || !backend_) {
      typename Backend::Params params = p_.backend;
      if constexpr (requires { params.initial_gyro_bias_sigma; })
        if (w.initial_gyro_bias_sigma > 0) params.initial_gyro_bias_sigma = w.initial_gyro_bias_sigma;
      if constexpr (requires { params.initial_latency; })  // a sensor's latency outlives the window
        if (backend_)
          for (int sensor = 0; sensor < 2; ++sensor) params.initial_latency[static_cast<std::size_t>(sensor)] = backend_->latency(sensor);
      backend_ = std::make_unique<Backend>(rig_, params);
    }
    if constexpr (requires { backend_->setSigmaScale(0, 1.0); })
      for (int sensor = 0; sensor < 2; ++sensor) backend_->setSigmaScale(sensor, w.sigma_scale[static_cast<std::size_t>(sensor)]);
    if constexpr (requires { backend_->keepAsKeyframe(w.index); })
      if (w.keep_previous) backend_->keepAsKeyframe(*w.keep_previous);
    backend_->addFrame(w.index, w.predicted, std::move(w.preintegration), w.keyframe, w.motion);
    const auto observe = [&](const typename Work::Track& t, std::size_t i) {
      const features::Observation& o = t.history[i];
      if constexpr (requires { backend_->addObservation(o.frame, t.sensor, t.id, Eigen::Vector2d(), t.velocity[i]); })
        backend_->addObservation(o.frame, t.sensor, t.id, o.px.template cast<double>(), t.velocity[i]);
      else
        backend_->addObservation(o.frame, t.sensor, t.id, o.px.template cast<double>());
    };
    for (const auto& t : w.tracks) {
      if (!backend_->hasLandmark(t.id)) {
        backend_->setLandmark(t.id, t.p_W);
        for (std::size_t i = 0; i < t.history.size(); ++i) observe(t, i);
      } else {
        observe(t, t.history.size() - 1);
      }
    }
    const backend::OptimizationReport report = backend_->optimize();
    Result r;
    r.report = report;
    r.disowned = w.disowned;
    auto s = backend_->state(w.index);
    if (!report.usable || !s || !sane(*s)) {  // diverged: start over (finish() reports the best guess)
      r.output.status = TrackingStatus::Lost;
      r.diverged = r.failed = true;
      s = sane(w.predicted) ? w.predicted : *state_;
      s->t = w.t;
    } else if (w.restarted) {
      r.output.status = TrackingStatus::Reinitialized;
    }
    r.output.gauge = w.gauge;
    r.state = *s;
    for (const std::size_t id : backend_->frameIds())
      if (const auto x = backend_->state(id)) r.poses.emplace_back(id, x->T_W_B);
    for (const auto& [id, p] : backend_->landmarks()) r.landmarks[id] = p;
    Output& o = r.output;
    o.index = w.index;
    o.t = w.t;
    setState(o, *s);
    o.tracks_events = w.tracks_events;
    o.tracks_frames = w.tracks_frames;
    o.landmarks_in_window = r.landmarks.size();
    o.still = w.motion.still;
    o.hold = w.motion.hold.has_value();
    o.hover_px = w.hover_px;
    o.keyframe = w.keyframe;
    o.imu_chi2 = report.imu_chi2;
    o.sensors = w.sensors;
    for (std::size_t sensor = 0; sensor < 2; ++sensor) {
      o.sensors[sensor].residuals = report.residuals[sensor];
      o.sensors[sensor].outliers = report.outliers[sensor];
      o.sensors[sensor].rms_px = report.rms_px[sensor];
      o.sensors[sensor].latency = report.latency[sensor];
    }
    o.main_sensor = w.main_sensor;
    o.event_rate = w.event_rate;
    o.event_window = w.event_window;
    o.darker = w.darker;
    o.times = w.times;
    o.times.backend = since(t0);
    if (p_.output_landmarks)
      for (const auto& [id, p] : r.landmarks) o.landmarks.push_back(p);
    return r;
  }

  // The output's pose (of the body, and of the standard camera or else the event camera),
  // velocity and biases.
  void setState(Output& o, const imu::NavState& s) const {
    o.T_W_B = s.T_W_B;
    o.T_W_C = s.T_W_B * rig_.camera(C::use_frames ? camera::kStandardCamera : camera::kEventCamera).T_B_C;
    o.v_W = s.v_W;
    o.bias = s.bias;
  }

  // The state to restart from when lost at `now`: the oldest healthy estimate of the last
  // 1.5 s (the disagreement grew for some frames before the verdict), predicted to now by
  // the IMU; without one, the lost state's pose at rest.
  imu::NavState recoverFromLoss(const imu::NavState& now) const {
    for (const auto& h : healthy_) {
      const auto samples = imuBetween(h.t, now.t);
      if (samples.size() < 2 || samples.front().t > h.t + milliseconds(5) || samples.back().t < now.t - milliseconds(5)) continue;
      imu::NavState s = imu::predict(h, imu::Preintegration(rig_.imu, h.bias, samples), p_.backend.gravity);
      s.t = now.t;
      if (sane(s)) return s;
    }
    imu::NavState s = now;
    s.v_W.setZero();
    s.bias = {};
    return s;
  }

  bool sane(const imu::NavState& s) const {
    return s.T_W_B.translation().allFinite() && s.T_W_B.quaternion().coeffs().allFinite() && s.v_W.allFinite() &&
           s.bias.gyro.allFinite() && s.bias.acc.allFinite() && s.v_W.norm() < p_.max_speed &&
           s.bias.gyro.norm() < p_.max_gyro_bias && s.bias.acc.norm() < p_.max_acc_bias;
  }

  Output collect() {
    return finish(job_.get());
  }

  // Applies a backend result: the state for the next prediction, refined poses and
  // landmarks for the frontends.
  Output finish(Result r) {
    Output& o = r.output;
    const Verdict verdict = r.diverged ? Verdict::Healthy : health_.afterOptimization(r.report, o.still || o.hold, r.disowned);
    if (verdict == Verdict::Blind && o.status == TrackingStatus::Tracking) o.status = TrackingStatus::ImuOnly;
    const bool relost = verdict == Verdict::Lost && last_lost_ && o.t - *last_lost_ < p_.relost_window;
    const bool adrift = verdict == Verdict::Adrift;
    if (r.failed || verdict == Verdict::Lost || adrift) {
      // The best guess is the last healthy estimate, carried forward by the IMU alone.
      r.state = recoverFromLoss(r.state);
      o.status = TrackingStatus::Lost;
      setState(o, r.state);
      ++stats_.lost;
      if (r.failed || relost || adrift) {
        // The optimisation diverged, the restart from the last healthy estimate did not
        // hold, or the tracks have found nothing to fit for health.max_adrift_frames (the
        // last healthy estimate is older still): the Initializer starts over from the next
        // frame.
        last_lost_.reset();
        reinitialize_ = true;
      } else {
        // The IMU and the tracks disagree beyond their noise, frame after frame: the next
        // frame starts a new window from that guess.
        last_lost_ = o.t;
        r.poses.clear();
        r.landmarks.clear();
        r.diverged = true;
        ++stats_.reinitializations;
        fresh_ = true;
        restart_pending_ = true;
      }
    } else if (verdict == Verdict::Healthy && o.status == TrackingStatus::Tracking) {
      healthy_.push_back(r.state);
      while (healthy_.size() > 2 && healthy_.back().t - healthy_.front().t > milliseconds(1500)) healthy_.pop_front();
    }
    state_ = r.state;
    history_.push_back(r.state);
    while (history_.size() > 2 && history_.back().t - history_.front().t > milliseconds(1000)) history_.pop_front();
    landmarks_ = r.landmarks;
    const auto update = [&](Frontend* f, std::size_t role) {
      if (!f) return;
      const SE3& T_B_C = rig_.camera(role).T_B_C;
      for (const auto& [id, T_W_B] : r.poses) f->setPose(id, T_W_B * T_B_C);
      f->setLandmarks(r.landmarks);
    };
    update(events_frontend_.get(), camera::kEventCamera);
    update(frames_frontend_.get(), camera::kStandardCamera);
    if (r.diverged) restartFrontends();  // tracks triangulated from the diverged poses would only pull it off again
    if (o.status == TrackingStatus::Lost) healthy_.clear();
    ++stats_.outputs;
    stats_.total += r.output.times;
    return r.output;
  }

  camera::Rig rig_;
  ParamsType p_;
  typename C::Initializer init_;
  typename C::Window window_;
  typename C::Depth depth_;
  events::EventFrameRenderer renderer_;
  events::EventRateGate gate_;
  events::BrightnessStepDetector step_;
  std::optional<Timestamp> step_floor_;  // the last brightness step's frame: windows start after it
  EventBuffer events_;
  std::deque<ImuSample> imu_;
  std::unique_ptr<Frontend> events_frontend_, frames_frontend_;
  std::unique_ptr<Backend> backend_;
  std::optional<imu::NavState> state_;  // the latest estimate
  imu::NavState handed_;                // the prediction of the frame last given to the backend
  double event_window_ = 0;  // s, the last event frame's window
  // Before the first state: the gyroscope's rotation, position zero (reset when a state begins).
  std::optional<imu::NavState> provisional_;
  std::map<Timestamp, std::size_t> provisional_frames_;  // frame time → bundle index, before initialisation
  std::optional<std::size_t> adopted_;  // the bundle whose tracks the initialisation handed over
  bool fresh_ = false;                  // state_ comes from initialisation: no IMU link yet
  double init_gyro_bias_sigma_ = 0;     // rad/s, the initialiser's gyro bias σ for the window it starts (0: the backend's)
  bool restart_pending_ = false;        // judged lost: the next frame starts a new window
  bool reinitialize_ = false;           // given up: the next frame goes to the Initializer
  bool restarted_ = false;              // re-initialised: the next output starts a new gauge
  std::size_t gauge_ = 0;
  SE3 gauge_T_;                         // the current gauge from the Initializer's frame
  std::optional<imu::NavState> anchor_;  // the last estimate before a re-initialisation
  std::optional<Timestamp> last_lost_;  // the last restart from the last healthy estimate
  std::deque<imu::NavState> history_;   // recent estimates, for the event windows' motion
  std::deque<imu::NavState> healthy_;   // recent estimates judged healthy, to restart from when lost
  std::map<std::uint64_t, Eigen::Vector3d> landmarks_;  // the backend's, for the depth
  std::map<std::uint64_t, Eigen::Vector2f> keyframe_px_;
  std::size_t frames_since_keyframe_ = 0;
  std::optional<std::pair<std::size_t, std::size_t>> previous_agreeing_;  // the frame before: index, agreeing tracks
  struct Recent {
    std::size_t index;
    SE3 T_W_B;  // predicted
    const Frontend* frontend;  // the main one then
  };
  std::deque<Recent> recent_;  // the last frames, for the hover test
  static constexpr std::size_t kFrameTimes = 64;  // beyond the frontends' max_history
  std::deque<std::pair<std::size_t, Timestamp>> frame_times_;  // the last frames' times, for the tracks' velocities
  std::optional<Eigen::Vector3d> hold_position_;
  std::size_t hold_start_ = 0;  // the frame the hold position is from
  std::optional<std::size_t> released_;  // the frame the last hold ended
  SensorHealth health_;
  int main_ = SensorHealth::kFrames;
  double event_rate_ = 0;
  cv::Mat usable_;  // of the last standard frame
  std::vector<events::LandmarkInView> in_view_;
  cv::Mat event_frame_, event_image_;
  std::future<Result> job_;
  Stats stats_;
};

// The shipped configurations are compiled once, in the efio::estimator library.
extern template class Estimator<EventsFramesImu>;
extern template class Estimator<EventsImu>;
extern template class Estimator<FramesImu>;

}  // namespace efio::estimator
