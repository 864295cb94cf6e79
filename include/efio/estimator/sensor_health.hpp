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
// sees: the IMU residuals of the newest frames stay far beyond their noise.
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
  /// landmark yet, stays on the frames.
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
  /// Blind: fewer than `min_visual` visual residuals of the newest frame kept in the
  /// optimisation (the older frames' stay in the window), for longer than
  /// `max_blind_frames` frames in a row: the IMU alone carries the estimate.
  std::size_t min_visual = 10;
  std::size_t max_blind_frames = 24;
};

/// One sensor at one frame.
struct SensorState {
  bool tracked = false;            ///< its frontend ran on this frame
  std::size_t tracks = 0;          ///< tracks after this frame
  std::size_t persistent = 0;      ///< of them with a landmark
  std::size_t agreeing = 0;        ///< persistent tracks within agree_px of the prediction
  double prediction_px = std::numeric_limits<double>::quiet_NaN();  ///< median disagreement
  double usable = 1.0;             ///< usable fraction of the image (frames)
  double sigma_scale = 1.0;        ///< applied to its reprojection σ
  /// In the optimisation of this frame (filled by the estimator from the backend's report).
  std::size_t residuals = 0, outliers = 0;
  double rms_px = 0;               ///< of the kept residuals
};

enum class Verdict {
  Healthy,
  Blind,  ///< no sensor constrains the estimate any more: the IMU alone, drifting
  Lost,   ///< the IMU and the tracks cannot be reconciled
};

class SensorHealth {
 public:
  static constexpr int kEvents = 0, kFrames = 1;

  explicit SensorHealth(SensorHealthParams p = {}) : p_(p) {}
  const SensorHealthParams& params() const { return p_; }

  /// Starts a frame: clears the per-frame state of both sensors.
  void beginFrame() {
    for (auto& s : sensors_) s = SensorState{};
  }

  /// The usable area of a standard frame (`usable`: 255 where a patch may be); false when
  /// too little of it is usable to track at all.
  bool assessFrame(const cv::Mat& image, cv::Mat& usable) {
    sensors_[kFrames].usable = features::usableArea(image, usable, p_.usable);
    return sensors_[kFrames].usable >= p_.min_usable_fraction;
  }

  /// A sensor's tracks after its frontend ran on frame `frame` at the predicted camera pose:
  /// how many there are, and how far the persistent ones are from their landmarks there.
  template <class Frontend>
  void observeTracks(int sensor, const Frontend& f, std::size_t frame, const SE3& T_W_C_predicted) {
    SensorState& s = sensors_[static_cast<std::size_t>(sensor)];
    s.tracked = true;
    const SE3 T_C_W = T_W_C_predicted.inverse();
    std::vector<double> d;
    for (const auto& t : f.tracks()) {
      if (t.history.empty() || t.history.back().frame != frame) continue;
      ++s.tracks;
      if (!t.persistent) continue;
      ++s.persistent;
      const auto px = f.camera().project(T_C_W * t.p_W);
      if (!px) continue;
      d.push_back((*px - t.px.template cast<double>()).norm());
      if (d.back() <= p_.agree_px) ++s.agreeing;
    }
    if (d.size() >= 5) {
      std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
      s.prediction_px = d[d.size() / 2];
    }
    s.sigma_scale = std::isfinite(s.prediction_px) ? std::clamp(s.prediction_px / p_.reference_px, 1.0, p_.max_sigma_scale) : 1.0;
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
    if (main_ == kFrames && agreeing(kFrames) < p_.main_min_score && agreeing(kEvents) >= p_.main_min_score &&
        events > p_.switch_ratio * std::max(frames, 1.0))
      main_ = kEvents;
    else if (main_ == kEvents && (agreeing(kFrames) >= 2 * p_.main_min_score || frames > events))
      main_ = kFrames;
    return main_;
  }
  int main() const { return main_; }

  /// After the optimisation: whether the estimate is lost or blind.
  /// `held`: a still or hold prior constrained the frame (a still or hovering camera sees
  /// no parallax and has no landmarks, yet is not blind).
  Verdict afterOptimization(const backend::OptimizationReport& r, bool held = false) {
    imu_chi2_ = r.imu_chi2;
    blind_ = r.newest[0] + r.newest[1] < p_.min_visual && !held ? blind_ + 1 : 0;
    if (r.imu_chi2 >= 0) recent_chi2_.push_back(r.imu_chi2);
    while (recent_chi2_.size() > p_.lost_frames) recent_chi2_.pop_front();
    if (recent_chi2_.size() == p_.lost_frames) {
      std::vector<double> v(recent_chi2_.begin(), recent_chi2_.end());
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
      if (v[v.size() / 2] > p_.lost_imu_chi2) return Verdict::Lost;
    }
    return blind_ > p_.max_blind_frames ? Verdict::Blind : Verdict::Healthy;
  }

  /// Forgets the history (a restart: the new window owes nothing to the old one).
  void restart() { recent_chi2_.clear(); }

  const SensorState& sensor(int s) const { return sensors_[static_cast<std::size_t>(s)]; }
  double imuChi2() const { return imu_chi2_; }

 private:
  SensorHealthParams p_;
  std::array<SensorState, 2> sensors_{};
  int main_ = kFrames;
  double imu_chi2_ = -1;
  std::deque<double> recent_chi2_;
  std::size_t blind_ = 0;  // frames in a row without visual residuals
};

}  // namespace efio::estimator
