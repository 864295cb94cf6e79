#pragma once
// How much to trust each sensor, frame by frame: the usable area of the standard frames,
// how well each sensor's tracks agree with the IMU prediction, which sensor is the main
// one (it drives keyframe selection and the hover test), how much each is weighted in the
// optimisation, and whether the estimate is lost.
//
// The two sensors fail differently: frames saturate, go black and blur; event frames thin
// out when the camera slows down and fill with noise in the dark. Neither is always the
// better one, so each frame the sensor whose tracks agree with the IMU prediction is
// trusted, and one whose tracks disagree is weighted down before it can pull the estimate.
// The estimate itself is lost when the optimisation cannot reconcile the IMU with what it
// sees: the IMU residuals of the newest frames stay far beyond their noise, or the tracks
// go on while hardly any agrees with the estimate's landmarks any more.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <deque>
#include <limits>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "efio/backend/backend.hpp"
#include "efio/core/median.hpp"
#include "efio/core/se3.hpp"
#include "efio/features/usable_area.hpp"

namespace efio::estimator {

struct SensorHealthParams {
  features::UsableAreaParams usable{};
  /// A standard frame with a smaller usable fraction is not tracked at all.
  double min_usable_fraction = 0.05;
  /// px: a persistent track this close to its landmark's projection at the IMU-predicted
  /// pose agrees with the prediction.
  double agree_px = 2.0;
  /// The main sensor is the standard camera (its corners are the better localised) while
  /// it has `main_min_score` agreeing tracks; below, the events take over if they have
  /// that many and score `switch_ratio` times more (a score: agreeing tracks plus a tenth
  /// of the others), until the frames have twice `main_min_score` agreeing tracks or
  /// score more than the events again. Switching costs (keyframes and the hover test
  /// restart on the other sensor's tracks), so it is rare: a hover, where nothing has a
  /// landmark yet, stays on the frames. Frames that hardly track at all (fewer than
  /// `main_min_score` tracks, landmark or not: black, or saturated but for a dark rest)
  /// give way to events that track that many, before either has landmarks: as main they
  /// would make every frame a keyframe (no tracks to compare with the keyframe's) and
  /// judge the hover on nothing.
  double main_min_score = 20.0;
  double switch_ratio = 1.5;
  /// A sensor's reprojection σ is scaled by its median disagreement with the prediction
  /// over `reference_px`, between 1 and `max_sigma_scale`.
  double reference_px = 1.0;
  double max_sigma_scale = 4.0;
  /// Lost: the median of the newest IMU factor's χ² (15 degrees of freedom) over the last
  /// `lost_frames` frames beyond `lost_imu_chi2`.
  double lost_imu_chi2 = 150.0;
  std::size_t lost_frames = 8;
  /// Lost too when the tracks go on but the estimate disowns its landmarks: for
  /// `lost_frames` frames in a row, both sensors tracked with at least
  /// `new_view_min_tracks` tracks each, fewer than `lost_agreeing_fraction` of them agreeing
  /// with the prediction, and twice that fraction at most `lost_frames` frames before
  /// (landmarks it had, not a scene without any), on a frame with no still or hold prior
  /// (a hover's landmarks are not judged). A wrong IMU (a stuck or offset accelerometer)
  /// leaves no IMU residual to see: the window follows it, and the frontends drop every
  /// landmark that no longer reprojects, frame after frame (the few triangulated again
  /// from the wrong poses agree for a frame or two). It takes two witnesses: one sensor
  /// alone disagrees as much when it degrades (events + IMU in the dark, or with weak
  /// contrast, were judged lost and restarted, 0.55 % -> 3.3 %), so a configuration with
  /// one sensor is never judged this way. After a restart from the last healthy estimate
  /// (on probation, within the estimator's relost_window), the fraction itself is enough
  /// before the streak: the new window's landmarks are triangulated from a state the
  /// wrong IMU already carries, and fewer of them agree from the start (test_faults' offset
  /// accelerometer: 14 of 43 frame tracks, then 0 for 40 frames, never judged without it).
  double lost_agreeing_fraction = 0.2;
  /// Blind: fewer than `min_visual` visual residuals of the newest frame kept in the
  /// optimisation (the older frames' stay in the window), for longer than
  /// `max_blind_frames` frames in a row: the IMU alone carries the estimate.
  std::size_t min_visual = 10;
  std::size_t max_blind_frames = 24;
  /// Adrift: blind for `max_adrift_frames` frames in a row while a sensor tracked at least
  /// `new_view_min_tracks` tracks at every one of them. The tracks go on, yet none gives a
  /// residual: the estimate's poses are too far off to triangulate them or to keep its
  /// landmarks (a start in motion whose window went wrong, E+I on fast shapes: 3 s of
  /// imu-only at 3-6 m/s against a true 1 m/s). Darkness or a blank view leaves too few
  /// tracks to be judged so; with the frames going dark the events' tracks still count.
  std::size_t max_adrift_frames = 24;
  /// A new view: on every sensor of the configuration, tracked at this frame and the one
  /// before with at least `new_view_min_tracks` tracks then, fewer than `new_view_survival`
  /// of them went on (a kidnap, a cut in the recording). Fast motion ends tracks one by one
  /// at the border; this ends them all at once, wherever they were. A sensor not tracked at
  /// either frame (black frames, then the lights come on) cannot confirm it. An event frame
  /// whose window fell behind (it grew by more than `new_view_lag` of the time since the
  /// previous frame: fewer than its N events came in, as when the camera stops) still shows
  /// the old view, and neither confirms nor denies it.
  std::size_t new_view_min_tracks = 20;
  double new_view_survival = 0.1;
  double new_view_lag = 0.4;
};

/// One sensor at one frame.
struct SensorState {
  bool tracked = false;            ///< its frontend ran on this frame
  std::size_t tracks = 0;          ///< tracks after this frame
  std::size_t persistent = 0;      ///< of them with a landmark
  std::size_t agreeing = 0;        ///< persistent tracks within agree_px of the prediction
  std::size_t before = 0;          ///< tracks after the sensor's previous frame
  std::size_t continued = 0;       ///< of them tracked into this frame
  bool lagging = false;            ///< an event frame whose window fell behind (new_view_lag)
  double prediction_px = std::numeric_limits<double>::quiet_NaN();  ///< median disagreement
  double usable = 1.0;             ///< usable fraction of the image (frames)
  double sigma_scale = 1.0;        ///< applied to its reprojection σ
  double latency = 0;              ///< s, as the backend estimates it (SlidingWindowParams::estimate_latency)
  /// In the optimisation of this frame (filled by the estimator from the backend's report).
  std::size_t residuals = 0, outliers = 0;
  double rms_px = 0;               ///< of the kept residuals
};

enum class Verdict {
  Healthy,
  Blind,  ///< no sensor constrains the estimate any more: the IMU alone, drifting
  Lost,   ///< the IMU and the tracks cannot be reconciled
  Adrift, ///< blind while the tracks go on: the estimate is too far off to use them
};

class SensorHealth {
 public:
  static constexpr int kEvents = 0, kFrames = 1;

  explicit SensorHealth(SensorHealthParams p = {}) : p_(p) {}
  const SensorHealthParams& params() const { return p_; }

  /// Starts a frame: clears the per-frame state of both sensors.
  void beginFrame() {
    for (std::size_t i = 0; i < sensors_.size(); ++i) {
      if (!sensors_[i].tracked) last_[i] = {};  // a new view is judged on consecutive frames
      sensors_[i] = SensorState{};
    }
  }

  /// The usable area of a standard frame (`usable`: 255 where a patch may be); false when
  /// too little of it is usable to track at all.
  bool assessFrame(const cv::Mat& image, cv::Mat& usable) {
    sensors_[kFrames].usable = features::usableArea(image, usable, p_.usable);
    return sensors_[kFrames].usable >= p_.min_usable_fraction;
  }

  /// A sensor's tracks after its frontend ran on frame `frame` at the predicted camera pose:
  /// how many there are, and how far the persistent ones are from their landmarks there.
  /// `span`: the seconds of data in the image (an event frame's window; 0 for a frame), at
  /// time `t`.
  template <class Frontend>
  void observeTracks(int sensor, const Frontend& f, std::size_t frame, const SE3& T_W_C_predicted, double span = 0,
                     Timestamp t = 0) {
    SensorState& s = sensors_[static_cast<std::size_t>(sensor)];
    s.tracked = true;
    auto& last = last_[static_cast<std::size_t>(sensor)];
    s.lagging = last.frame && span - last.span > p_.new_view_lag * nsToSeconds(t - last.t);
    s.before = last.frame ? last.tracks : 0;
    const SE3 T_C_W = T_W_C_predicted.inverse();
    std::vector<double> d;
    for (const auto& t : f.tracks()) {
      if (t.history.empty() || t.history.back().frame != frame) continue;
      ++s.tracks;
      s.continued += t.history.size() >= 2 && last.frame && t.history[t.history.size() - 2].frame == *last.frame;
      if (!t.persistent) continue;
      ++s.persistent;
      const auto px = f.camera().project(T_C_W * t.p_W);
      if (!px) continue;
      d.push_back((*px - t.px.template cast<double>()).norm());
      if (d.back() <= p_.agree_px) ++s.agreeing;
    }
    if (d.size() >= 5) s.prediction_px = upperMedian(d);
    s.sigma_scale = std::isfinite(s.prediction_px) ? std::clamp(s.prediction_px / p_.reference_px, 1.0, p_.max_sigma_scale) : 1.0;
    last = {frame, s.tracks, span, t};
  }

  /// Whether this frame shows a new view (see new_view_survival): what the estimate knew
  /// of the scene is gone on every sensor at once. An event frame that fell behind neither
  /// confirms nor denies it.
  bool newView(bool has_events, bool has_frames) const {
    bool judged = false;
    for (int i = 0; i < 2; ++i) {
      if (!(i == kEvents ? has_events : has_frames)) continue;
      const SensorState& s = sensors_[static_cast<std::size_t>(i)];
      if (s.tracked && s.lagging) continue;
      if (!s.tracked || s.before < p_.new_view_min_tracks) return false;
      if (static_cast<double>(s.continued) >= p_.new_view_survival * static_cast<double>(s.before)) return false;
      judged = true;
    }
    return judged;
  }

  /// Whether the estimate has disowned its landmarks (see lost_agreeing_fraction). Call once per
  /// frame, after the sensors' tracks; `probation`: the estimate restarted from a loss lately.
  bool disowned(bool has_events, bool has_frames, bool probation = false) {
    if (!has_events || !has_frames) return false;
    bool all = true;
    for (int i = 0; i < 2; ++i) {
      const SensorState& s = sensors_[static_cast<std::size_t>(i)];
      Disowning& d = disowning_[static_cast<std::size_t>(i)];
      const double agreeing = static_cast<double>(s.agreeing), tracks = static_cast<double>(s.tracks);
      const bool bad = s.tracked && s.tracks >= p_.new_view_min_tracks && agreeing < p_.lost_agreeing_fraction * tracks;
      d.frames = bad ? d.frames + 1 : 0;
      const double had = (probation ? 1 : 2) * p_.lost_agreeing_fraction;
      d.since_landmarks = s.tracked && !bad && agreeing > 0 && agreeing >= had * tracks ? 0 : d.since_landmarks + 1;
      all = all && d.frames >= p_.lost_frames && d.since_landmarks <= d.frames + p_.lost_frames;
    }
    return all;
  }

  /// The main sensor for this frame among those the estimator has (see main_min_score).
  int chooseMain(bool has_events, bool has_frames) {
    if (!has_events) return main_ = kFrames;
    if (!has_frames) return main_ = kEvents;
    const auto score = [&](int s) {
      const SensorState& x = sensors_[static_cast<std::size_t>(s)];
      return static_cast<double>(x.agreeing) + 0.1 * static_cast<double>(x.tracks);
    };
    const double frames = score(kFrames), events = score(kEvents);
    const auto agreeing = [&](int s) { return static_cast<double>(sensors_[static_cast<std::size_t>(s)].agreeing); };
    const auto tracks = [&](int s) { return static_cast<double>(sensors_[static_cast<std::size_t>(s)].tracks); };
    const bool frames_fail = agreeing(kFrames) < p_.main_min_score && agreeing(kEvents) >= p_.main_min_score &&
                             events > p_.switch_ratio * std::max(frames, 1.0);
    const bool frames_blind = tracks(kFrames) < p_.main_min_score && tracks(kEvents) >= p_.main_min_score;
    if (main_ == kFrames && (frames_fail || frames_blind))
      main_ = kEvents;
    else if (main_ == kEvents && (agreeing(kFrames) >= 2 * p_.main_min_score || frames > events))
      main_ = kFrames;
    return main_;
  }
  int main() const { return main_; }

  /// After the optimisation: whether the estimate is lost or blind.
  /// `held`: a still or hold prior constrained the frame (a still or hovering camera sees
  /// no parallax and has no landmarks, yet is not blind).
  /// `disowned`: the frame's disowned() verdict.
  Verdict afterOptimization(const backend::OptimizationReport& r, bool held = false, bool disowned = false) {
    blind_ = r.newest[0] + r.newest[1] < p_.min_visual && !held ? blind_ + 1 : 0;
    const bool tracking = std::any_of(sensors_.begin(), sensors_.end(), [&](const SensorState& s) {
      return s.tracked && s.tracks >= p_.new_view_min_tracks;
    });
    adrift_ = blind_ > 0 && tracking ? adrift_ + 1 : 0;
    if (r.imu_chi2 >= 0) recent_chi2_.push_back(r.imu_chi2);
    while (recent_chi2_.size() > p_.lost_frames) recent_chi2_.pop_front();
    if (disowned && !held) return Verdict::Lost;
    if (recent_chi2_.size() == p_.lost_frames) {
      std::vector<double> v(recent_chi2_.begin(), recent_chi2_.end());
      if (upperMedian(v) > p_.lost_imu_chi2) return Verdict::Lost;
    }
    if (adrift_ >= p_.max_adrift_frames) return Verdict::Adrift;
    return blind_ > p_.max_blind_frames ? Verdict::Blind : Verdict::Healthy;
  }

  /// Forgets the history (a restart: the new window owes nothing to the old one).
  void restart() {
    recent_chi2_.clear();
    blind_ = 0;
    adrift_ = 0;
    last_ = {};
    disowning_ = {};
  }

  const SensorState& sensor(int s) const { return sensors_[static_cast<std::size_t>(s)]; }

 private:
  SensorHealthParams p_;
  std::array<SensorState, 2> sensors_{};
  int main_ = kFrames;
  std::deque<double> recent_chi2_;
  std::size_t blind_ = 0;   // frames in a row without visual residuals
  std::size_t adrift_ = 0;  // of them, in a row, with a sensor tracking (max_adrift_frames)
  struct Last {
    std::optional<std::size_t> frame;  // the sensor's previous tracked frame
    std::size_t tracks = 0;            // its tracks then
    double span = 0;                   // s, its image's
    Timestamp t = 0;
  };
  std::array<Last, 2> last_{};
  struct Disowning {
    std::size_t frames = 0;  // in a row with tracks but hardly any agreeing
    std::size_t since_landmarks = std::numeric_limits<std::size_t>::max() / 2;  // frames since enough agreed
  };
  std::array<Disowning, 2> disowning_{};
};

}  // namespace efio::estimator
