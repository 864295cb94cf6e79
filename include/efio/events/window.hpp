#pragma once
// Spatio-temporal windows of events (paper section III-A): which events of the buffer make
// the event frame at t_k. Each window is a policy satisfying the EventWindow concept.
#include <concepts>
#include <cstddef>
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
