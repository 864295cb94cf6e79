#pragma once
// A time slice of another source: only the measurements from `start` seconds after its
// first measurement, for `duration` seconds (or to the end). A run on a slice of a
// recording usually starts in motion.
#include <algorithm>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "efio/core/error.hpp"
#include "efio/core/source.hpp"
#include "efio/core/time.hpp"

namespace efio {

class SliceSource final : public Source {
 public:
  /// `duration` ≤ 0: to the end of the data.
  SliceSource(std::unique_ptr<Source> inner, double start, double duration = 0)
      : inner_(std::move(inner)), start_(secondsToNs(start)), duration_(duration > 0 ? secondsToNs(duration) : 0) {
    if (!inner_) throw ConfigError("SliceSource: no source");
    if (!(start >= 0)) throw ConfigError("--start must be a time in seconds, 0 or more");
    info_ = inner_->info();
  }

  const SourceInfo& info() const override { return info_; }
  DropCounts dropped() const override { return inner_->dropped(); }

  std::optional<Batch> next() override {
    while (!done_) {
      std::optional<Batch> b = inner_->next();
      if (!b) break;
      const auto span = timeSpan(*b);
      if (!span) continue;
      if (!from_) {
        from_ = span->first + start_;
        if (duration_ > 0) to_ = *from_ + duration_;
      }
      if (to_ && span->first >= *to_) break;
      if (span->last < *from_) continue;  // before the slice
      keep(b->events);
      keep(b->imu);
      keep(b->frames);
      keep(b->ground_truth);
      if (to_ && span->last >= *to_) done_ = true;
      if (!b->empty()) {
        seen_ = true;
        return b;
      }
    }
    done_ = true;
    if (!seen_ && from_)
      throw ConfigError(info_.name + ": --start " + std::to_string(nsToSeconds(start_)) + " s is beyond the end of the data");
    return std::nullopt;
  }

 private:
  template <class T>
  void keep(std::vector<T>& items) const {
    std::erase_if(items, [&](const T& x) { return x.t < *from_ || (to_ && x.t >= *to_); });
  }

  std::unique_ptr<Source> inner_;
  SourceInfo info_;
  Duration start_, duration_;
  std::optional<Timestamp> from_, to_;
  bool done_ = false, seen_ = false;
};

}  // namespace efio
