#pragma once
// A Source over measurements held in memory, delivered in time slices: for tests, and for
// users who already hold their data; and readAll, its inverse.
#include <algorithm>
#include <functional>
#include <string>
#include <utility>

#include "efio/core/error.hpp"
#include "efio/core/source.hpp"

namespace efio {

class MemorySource final : public Source {
 public:
  /// `batch_duration`: the time span of each batch.
  MemorySource(SourceInfo info, Batch all, Duration batch_duration = milliseconds(50))
      : info_(std::move(info)), all_(std::move(all)), batch_(batch_duration) {
    if (batch_ <= 0) throw ConfigError("MemorySource: batch duration must be positive");
    info_.has_events = info_.has_events || !all_.events.empty();
    info_.has_imu = info_.has_imu || !all_.imu.empty();
    info_.has_frames = info_.has_frames || !all_.frames.empty();
    info_.has_ground_truth = info_.has_ground_truth || !all_.ground_truth.empty();
    Timestamp start = INT64_MAX;
    if (!all_.events.empty()) start = std::min(start, all_.events.front().t);
    if (!all_.imu.empty()) start = std::min(start, all_.imu.front().t);
    if (!all_.frames.empty()) start = std::min(start, all_.frames.front().t);
    if (!all_.ground_truth.empty()) start = std::min(start, all_.ground_truth.front().t);
    next_start_ = start;
  }

  const SourceInfo& info() const override { return info_; }

  std::optional<Batch> next() override {
    if (e_ == all_.events.size() && i_ == all_.imu.size() && f_ == all_.frames.size() && g_ == all_.ground_truth.size())
      return std::nullopt;
    const Timestamp end = next_start_ + batch_;
    next_start_ = end;
    Batch b;
    take(all_.events, e_, end, b.events);
    take(all_.imu, i_, end, b.imu);
    take(all_.frames, f_, end, b.frames);
    take(all_.ground_truth, g_, end, b.ground_truth);
    return b;
  }

 private:
  // Items are taken in stored order while their time is before `end`; an item out of
  // order stays in its place, so the consumer sees the disorder as it was stored.
  template <class T>
  static void take(const std::vector<T>& from, std::size_t& i, Timestamp end, std::vector<T>& to) {
    while (i < from.size() && from[i].t < end) to.push_back(from[i++]);
  }

  SourceInfo info_;
  Batch all_;
  Duration batch_;
  Timestamp next_start_ = 0;
  std::size_t e_ = 0, i_ = 0, f_ = 0, g_ = 0;
};

/// Every batch of a source, concatenated in memory (to replay it, e.g. through a
/// MemorySource). `each` sees every batch as it is read, for progress.
inline Batch readAll(Source& source, const std::function<void(const Batch&)>& each = {}) {
  Batch all;
  while (auto b = source.next()) {
    if (each) each(*b);
    all.events.insert(all.events.end(), b->events.begin(), b->events.end());
    all.imu.insert(all.imu.end(), b->imu.begin(), b->imu.end());
    all.frames.insert(all.frames.end(), std::make_move_iterator(b->frames.begin()), std::make_move_iterator(b->frames.end()));
    all.ground_truth.insert(all.ground_truth.end(), b->ground_truth.begin(), b->ground_truth.end());
  }
  return all;
}

}  // namespace efio
