#pragma once
// Spatio-temporal windows of events (paper section III-A): which events of the buffer make
// the event frame at t_k. Each window is a policy satisfying the EventWindow concept.
#include <algorithm>
#include <concepts>
#include <cstddef>
#include <limits>
#include <span>

#include "efio/core/event_buffer.hpp"

namespace efio::events {

/// A window policy: selects the events of the frame at t_k from the buffer.
template <class W>
concept EventWindow = requires(const W w, const EventBuffer& buffer, Timestamp t_k) {
  typename W::Params;
  { w.select(buffer, t_k) } -> std::same_as<std::span<const Event>>;
};

/// The paper's window: the N events before t_k (N adapts the duration to the event rate).
/// With fewer than N events in the buffer, all of them.
class FixedCountWindow {
 public:
  struct Params {
    std::size_t count = 15000;  ///< N; the paper used 20 000 on the quadrotor (DAVIS240)
  };
  FixedCountWindow() = default;
  explicit FixedCountWindow(Params p) : p_(p) {}
  std::span<const Event> select(const EventBuffer& buffer, Timestamp t_k) const {
    return buffer.lastBefore(t_k, p_.count);
  }
  const Params& params() const { return p_; }

 private:
  Params p_;
};

/// The events of a fixed time span before t_k (for events+IMU at a fixed rate).
class FixedDurationWindow {
 public:
  struct Params {
    Duration span = milliseconds(30);
  };
  FixedDurationWindow() = default;
  explicit FixedDurationWindow(Params p) : p_(p) {}
  std::span<const Event> select(const EventBuffer& buffer, Timestamp t_k) const {
    return buffer.sliceTime(t_k - p_.span + 1, t_k + 1);  // (t_k − span, t_k]
  }
  const Params& params() const { return p_; }

 private:
  Params p_;
};

static_assert(EventWindow<FixedCountWindow>);
static_assert(EventWindow<FixedDurationWindow>);

/// A global change of the light (the lights going out or on) makes every pixel fire within
/// a few milliseconds, nearly all with one polarity: an event frame of those events shows
/// noise, not the scene's edges, and tracking on it ends every track. A window is such a
/// step when one polarity has `min_polarity_share` of its events and they come at
/// `min_rate_ratio` times the rate of the last window that was not a step (efio_sim's ÷50:
/// 17-70x; a fast motion before it brings that down). A motion that starts, however
/// suddenly, gives both polarities (an edge's two sides); the rate keeps a sensor's own
/// imbalance at a steady rate (a real pixel's leak events are ON) from counting.
class BrightnessStepDetector {
 public:
  struct Params {
    double min_polarity_share = 0.9;
    double min_rate_ratio = 3;
  };
  BrightnessStepDetector() = default;
  explicit BrightnessStepDetector(Params p) : p_(p) {}

  /// Whether `window` (time-ordered) is a step; any other window becomes the reference.
  bool isStep(std::span<const Event> window) {
    if (window.size() < 2) return false;
    std::size_t on = 0;
    for (const Event& e : window) on += e.polarity;
    const double n = static_cast<double>(window.size());
    const double share = std::max(static_cast<double>(on), n - static_cast<double>(on)) / n;
    const double span = nsToSeconds(window.back().t - window.front().t);
    const double rate = span > 0 ? n / span : std::numeric_limits<double>::infinity();
    const bool step = reference_rate_ > 0 && share >= p_.min_polarity_share && rate >= p_.min_rate_ratio * reference_rate_;
    if (!step && span > 0) reference_rate_ = rate;
    if (step) darker_ = 2 * on < window.size();
    return step;
  }
  /// Whether the last step was the light going down (mostly OFF events): until a step up,
  /// the scene is darker than before it.
  bool darker() const { return darker_; }
  void reset() {
    reference_rate_ = 0;
    darker_ = false;
  }
  const Params& params() const { return p_; }

 private:
  Params p_;
  double reference_rate_ = 0;  // events/s of the last window that was not a step
  bool darker_ = false;
};

/// The paper's no-motion detector: the event rate over the last 20 ms; below 10³ events/s
/// the sensor is taken as still (and the backend adds a zero-velocity prior).
class EventRateGate {
 public:
  struct Params {
    Duration window = milliseconds(20);
    double min_rate = 1e3;  ///< events/s
  };
  EventRateGate() = default;
  explicit EventRateGate(Params p) : p_(p) {}

  /// Events per second in (t − window, t].
  double rate(const EventBuffer& buffer, Timestamp t) const {
    const auto events = buffer.sliceTime(t - p_.window + 1, t + 1);
    return static_cast<double>(events.size()) / nsToSeconds(p_.window);
  }
  bool isStill(const EventBuffer& buffer, Timestamp t) const { return rate(buffer, t) < p_.min_rate; }
  const Params& params() const { return p_; }

 private:
  Params p_;
};

}  // namespace efio::events
