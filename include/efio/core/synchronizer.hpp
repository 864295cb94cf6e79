#pragma once
// The synchronizer turns any Source into one bundle per clock tick: per standard frame
// (the paper's mode), or, without frames, at a fixed rate or every N events. A bundle at
// t_k holds the frame, every event with t <= t_k not yet delivered, and the IMU samples
// covering [t_{k-1}, t_k] with both boundary samples interpolated at exactly t_{k-1} and
// t_k (on the camera clock: the rig's time offset is removed from IMU timestamps).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "efio/core/error.hpp"
#include "efio/core/source.hpp"

namespace efio {

struct SynchronizerParams {
  enum class Clock {
    Frames,      ///< one bundle per standard frame
    FixedRate,   ///< one bundle every `period`
    EventCount,  ///< one bundle every `events_per_tick` events
  };
  Clock clock = Clock::Frames;
  Duration period = milliseconds(20);
  std::size_t events_per_tick = 15000;
  /// Kalibr's timeshift_cam_imu: t_imu = t_cam + offset, so IMU samples move by −offset.
  Duration time_offset_cam_imu = 0;
  /// Out-of-order or late samples are an error by default; when tolerant they are dropped
  /// and counted.
  bool tolerate_disorder = false;
  /// IMU samples that are non-finite or beyond these magnitudes are rejected and counted
  /// (DropCounts::invalid_imu), in either mode: one corrupt sample must not stop a robot's
  /// estimator, nor be integrated. The DAVIS's MPU-6150 saturates at 16 g and 2000 °/s.
  double max_acc = 200.0;   ///< m/s², per axis
  double max_gyro = 40.0;   ///< rad/s, per axis
  /// The boundary sample at a tick is interpolated; across a wider hole in the IMU the
  /// bundle is marked as a gap instead (Bundle::imu_gap).
  Duration max_imu_gap = milliseconds(100);
  /// A stream that lags the others by more than this is treated as having a gap.
  Duration max_lookahead = milliseconds(1000);
};

struct Bundle {
  std::size_t index = 0;
  Timestamp t = 0;       ///< t_k: the frame time or the tick
  Timestamp t_prev = 0;  ///< t_{k-1} (for the first bundle: its first measurement)
  std::optional<Frame> frame;
  EventArray events;            ///< every event with t_{k-1} < t <= t_k (first: t <= t_0)
  std::vector<ImuSample> imu;   ///< from t_{k-1} to t_k, boundaries interpolated
  Trajectory ground_truth;      ///< ground-truth poses with t_{k-1} < t <= t_k
  bool imu_gap = false;         ///< the IMU does not reach t_k (dropout or end of data) or has a hole here
};

class Synchronizer {
 public:
  Synchronizer(Source& source, SynchronizerParams params = {}) : source_(source), params_(params) {
    const auto& info = source.info();
    if (params_.clock == SynchronizerParams::Clock::Frames && !info.has_frames)
      throw ConfigError(info.name + ": no standard frames to synchronize on (use a fixed-rate or event-count clock)");
    if (params_.clock == SynchronizerParams::Clock::EventCount && !info.has_events)
      throw ConfigError(info.name + ": no events to count");
    if (params_.clock == SynchronizerParams::Clock::FixedRate && params_.period <= 0)
      throw ConfigError("synchronizer: the tick period must be positive");
    if (params_.clock == SynchronizerParams::Clock::EventCount && params_.events_per_tick == 0)
      throw ConfigError("synchronizer: events_per_tick must be positive");
  }

  /// The next bundle, or nullopt when the source is exhausted.
  std::optional<Bundle> next() {
    const std::optional<Timestamp> tick = nextTick();
    if (!tick) return std::nullopt;
    const Timestamp t = *tick;
    fillUpTo(t);

    Bundle b;
    b.index = index_++;
    b.t = t;
    b.t_prev = last_tick_ ? *last_tick_ : firstTime(t);
    if (params_.clock == SynchronizerParams::Clock::Frames) {
      b.frame = std::move(frames_.front());
      frames_.pop_front();
    }
    takeEvents(t, b.events);
    takeImu(t, b);
    while (!ground_truth_.empty() && ground_truth_.front().t <= t) {
      b.ground_truth.push_back(ground_truth_.front());
      ground_truth_.pop_front();
    }
    last_tick_ = t;
    return b;
  }

  /// Measurements dropped by the synchronizer (tolerant mode) and by the source.
  DropCounts dropped() const {
    DropCounts d = source_.dropped();
    d.events += dropped_.events;
    d.imu += dropped_.imu;
    d.frames += dropped_.frames;
    d.ground_truth += dropped_.ground_truth;
    d.invalid_imu += dropped_.invalid_imu;
    return d;
  }

 private:
  // ---- the clock -------------------------------------------------------------------
  std::optional<Timestamp> nextTick() {
    using Clock = SynchronizerParams::Clock;
    switch (params_.clock) {
      case Clock::Frames:
        while (frames_.empty() && pull()) {}
        if (frames_.empty()) return std::nullopt;
        return frames_.front().t;
      case Clock::EventCount:
        while (pendingEvents() < params_.events_per_tick && pull()) {}
        if (pendingEvents() == 0) return std::nullopt;
        return events_[events_head_ + std::min(params_.events_per_tick, pendingEvents()) - 1].t;
      case Clock::FixedRate: {
        while (!anyData() && pull()) {}
        if (!last_tick_) {
          if (!anyData()) return std::nullopt;
          return firstTime(0) + params_.period;
        }
        const Timestamp t = *last_tick_ + params_.period;
        while (!anyDataAfter(*last_tick_) && pull()) {}
        if (!anyDataAfter(*last_tick_)) return std::nullopt;
        return t;
      }
    }
    return std::nullopt;
  }

  // Pulls batches until every stream is known complete up to t, the source ends, or a
  // stream lags the furthest one by more than max_lookahead (a gap).
  void fillUpTo(Timestamp t) {
    const auto& info = source_.info();
    auto complete = [&] {
      const bool events_ok = !info.has_events || (last_event_ && *last_event_ > t);
      const bool imu_ok = !info.has_imu || (last_imu_ && *last_imu_ >= t);
      // (frames need no wait: the clock already holds the frame at t)
      const bool gt_ok = !info.has_ground_truth || (last_gt_ && *last_gt_ >= t);
      if (events_ok && imu_ok && gt_ok) return true;
      return furthest_ > t + params_.max_lookahead;
    };
    while (!complete() && pull()) {}
  }

  bool pull() {
    if (done_) return false;
    std::optional<Batch> batch = source_.next();
    if (!batch) {
      done_ = true;
      return false;
    }
    for (const auto& e : batch->events) addEvent(e);
    for (auto s : batch->imu) addImu(s);
    for (auto& f : batch->frames) addFrame(std::move(f));
    for (const auto& g : batch->ground_truth) addGroundTruth(g);
    return true;
  }

  // ---- arrival checks ----------------------------------------------------------------
  static std::string seconds(Timestamp t) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.9f s", nsToSeconds(t));
    return buf;
  }

  // Returns false when the sample is to be dropped; throws when not tolerant.
  // `strictly`: timestamps must increase (IMU, frames), not merely not decrease (events).
  // `late_at_tick`: a sample exactly at the last tick was already delivered (events).
  bool accept(const char* stream, Timestamp t, const std::optional<Timestamp>& last, bool strictly, bool late_at_tick,
              std::size_t& count) {
    const bool backwards = last && (strictly ? t <= *last : t < *last);
    const bool late = last_tick_ && (late_at_tick ? t <= *last_tick_ : t < *last_tick_);
    if (!backwards && !late) return true;
    if (!params_.tolerate_disorder) {
      if (backwards)
        throw DataError(source_.info().name + ": " + stream + ": sample at t = " + seconds(t) +
                        (strictly ? " is not after" : " is before") + " the previous one at " + seconds(*last));
      throw DataError(source_.info().name + ": " + stream + ": sample at t = " + seconds(t) +
                      " arrived after the bundle at " + seconds(*last_tick_) + " was delivered (late)");
    }
    ++count;
    return false;
  }

  void addEvent(const Event& e) {
    if (!accept("events", e.t, last_event_, false, true, dropped_.events)) return;
    last_event_ = e.t;
    furthest_ = std::max(furthest_, e.t);
    events_.push_back(e);
  }

  void addImu(ImuSample s) {
    s.t -= params_.time_offset_cam_imu;
    if (!s.acc.allFinite() || !s.gyro.allFinite() || s.acc.cwiseAbs().maxCoeff() > params_.max_acc ||
        s.gyro.cwiseAbs().maxCoeff() > params_.max_gyro) {
      ++dropped_.invalid_imu;
      return;
    }
    if (!accept("imu", s.t, last_imu_, true, false, dropped_.imu)) return;
    last_imu_ = s.t;
    furthest_ = std::max(furthest_, s.t);
    imu_.push_back(s);
  }

  void addFrame(Frame f) {
    if (params_.clock != SynchronizerParams::Clock::Frames) return;  // frames are the clock or unused
    if (!accept("frames", f.t, last_frame_, true, true, dropped_.frames)) return;
    last_frame_ = f.t;
    furthest_ = std::max(furthest_, f.t);
    frames_.push_back(std::move(f));
  }

  void addGroundTruth(const StampedPose& g) {
    if (!accept("ground truth", g.t, last_gt_, true, true, dropped_.ground_truth)) return;
    last_gt_ = g.t;
    ground_truth_.push_back(g);
  }

  // ---- taking data out -----------------------------------------------------------------
  std::size_t pendingEvents() const { return events_.size() - events_head_; }

  void takeEvents(Timestamp t, EventArray& out) {
    const auto first = events_.begin() + static_cast<std::ptrdiff_t>(events_head_);
    const auto last = std::upper_bound(first, events_.end(), t, [](Timestamp x, const Event& e) { return x < e.t; });
    out.assign(first, last);
    events_head_ += static_cast<std::size_t>(last - first);
    if (events_head_ > 4096 && events_head_ * 2 > events_.size()) {  // keep memory bounded
      events_.erase(events_.begin(), events_.begin() + static_cast<std::ptrdiff_t>(events_head_));
      events_head_ = 0;
    }
  }

  static ImuSample interpolate(const ImuSample& a, const ImuSample& b, Timestamp t) {
    if (b.t == a.t) return a;
    const double s = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
    return {t, a.acc + s * (b.acc - a.acc), a.gyro + s * (b.gyro - a.gyro)};
  }

  void takeImu(Timestamp t, Bundle& b) {
    ImuSample before{};  // the last sample before t (or the previous boundary)
    bool has_before = boundary_.has_value();
    if (has_before) {
      before = *boundary_;
      b.imu.push_back(before);
    }
    while (!imu_.empty() && imu_.front().t < t) {
      if (!has_before || imu_.front().t > before.t) b.imu.push_back(imu_.front());
      before = imu_.front();
      has_before = true;
      imu_.pop_front();
    }
    if (!imu_.empty() && (has_before || imu_.front().t == t)) {
      // imu_.front().t >= t: the boundary sample at exactly t (it stays for the next bundle)
      boundary_ = has_before ? interpolate(before, imu_.front(), t) : imu_.front();
      b.imu.push_back(*boundary_);
      if (has_before && imu_.front().t - before.t > params_.max_imu_gap) b.imu_gap = true;
      return;
    }
    b.imu_gap = source_.info().has_imu;
    if (has_before) boundary_ = before;
  }

  // ---- helpers -----------------------------------------------------------------------
  bool anyData() const { return pendingEvents() > 0 || !imu_.empty() || !frames_.empty(); }
  bool anyDataAfter(Timestamp t) const {
    return (pendingEvents() > 0 && events_.back().t > t) || (!imu_.empty() && imu_.back().t > t);
  }
  Timestamp firstTime(Timestamp fallback) const {
    std::optional<Timestamp> first;
    auto consider = [&](Timestamp x) { first = first ? std::min(*first, x) : x; };
    if (pendingEvents() > 0) consider(events_[events_head_].t);
    if (!imu_.empty()) consider(imu_.front().t);
    if (!frames_.empty()) consider(frames_.front().t);
    return first ? *first : fallback;
  }

  Source& source_;
  SynchronizerParams params_;
  bool done_ = false;
  std::size_t index_ = 0;
  std::optional<Timestamp> last_tick_;

  std::vector<Event> events_;
  std::size_t events_head_ = 0;
  std::deque<ImuSample> imu_;
  std::deque<Frame> frames_;
  std::deque<StampedPose> ground_truth_;
  std::optional<ImuSample> boundary_;  // the interpolated sample at the last tick

  std::optional<Timestamp> last_event_, last_imu_, last_frame_, last_gt_;
  Timestamp furthest_ = INT64_MIN;
  DropCounts dropped_;
};

}  // namespace efio
