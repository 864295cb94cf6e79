#pragma once
// The most recent events, in bounded memory, with zero-copy slices by time or by count.
#include <algorithm>
#include <cassert>
#include <cstddef>
#include <span>
#include <vector>

#include "efio/core/error.hpp"
#include "efio/core/event.hpp"

namespace efio {

/// Keeps at least the last `capacity` events pushed. Storage is one contiguous array of
/// 2 × capacity: when it fills, the newest `capacity` events move to its front, so pushing
/// is amortised O(1) and every slice is a plain span into the array.
/// Slices stay valid until the next push.
class EventBuffer {
 public:
  explicit EventBuffer(std::size_t capacity) : capacity_(capacity) {
    if (capacity == 0) throw ConfigError("EventBuffer: capacity must be positive");
    storage_.reserve(2 * capacity);
  }

  std::size_t capacity() const noexcept { return capacity_; }
  std::size_t size() const noexcept { return storage_.size() - begin_; }
  bool empty() const noexcept { return size() == 0; }
  /// Events the storage can hold: always 2 × capacity.
  std::size_t allocated() const noexcept { return storage_.capacity(); }

  /// Appends events in time order (checked against the newest event held).
  void push(std::span<const Event> events) {
    if (events.empty()) return;
    if (!empty() && events.front().t < storage_.back().t)
      throw DataError("EventBuffer: events out of time order");
    while (!events.empty()) {
      if (storage_.size() == storage_.capacity()) compact();
      const std::size_t room = storage_.capacity() - storage_.size();
      const std::size_t n = std::min(room, events.size());
      storage_.insert(storage_.end(), events.begin(), events.begin() + n);
      events = events.subspan(n);
    }
    if (size() > capacity_) begin_ = storage_.size() - capacity_;
  }
  void push(const Event& e) { push(std::span<const Event>(&e, 1)); }

  /// Every event held, oldest first.
  std::span<const Event> all() const noexcept { return {storage_.data() + begin_, size()}; }

  /// Events with t0 <= t < t1.
  std::span<const Event> sliceTime(Timestamp t0, Timestamp t1) const {
    const auto events = all();
    const auto first = std::lower_bound(events.begin(), events.end(), t0, byTime);
    const auto last = std::lower_bound(first, events.end(), t1, byTime);
    return {first, last};
  }

  /// The last `count` events with t <= t_end (fewer if fewer are held).
  std::span<const Event> lastBefore(Timestamp t_end, std::size_t count) const {
    const auto events = all();
    const auto last = std::upper_bound(events.begin(), events.end(), t_end,
                                       [](Timestamp t, const Event& e) { return t < e.t; });
    const std::size_t n = std::min<std::size_t>(count, static_cast<std::size_t>(last - events.begin()));
    return {last - static_cast<std::ptrdiff_t>(n), last};
  }

  /// Drops events older than t.
  void dropBefore(Timestamp t) {
    const auto events = all();
    const auto first = std::lower_bound(events.begin(), events.end(), t, byTime);
    begin_ += static_cast<std::size_t>(first - events.begin());
  }

 private:
  static bool byTime(const Event& e, Timestamp t) { return e.t < t; }

  // Moves the retained tail of the array to its front; never reallocates.
  void compact() {
    const std::size_t keep = std::min(size(), capacity_);
    const std::size_t from = storage_.size() - keep;
    std::copy(storage_.begin() + static_cast<std::ptrdiff_t>(from), storage_.end(), storage_.begin());
    storage_.resize(keep);
    begin_ = 0;
    assert(storage_.capacity() == 2 * capacity_);
  }

  std::size_t capacity_;
  std::vector<Event> storage_;
  std::size_t begin_ = 0;  // index of the oldest event held
};

}  // namespace efio
