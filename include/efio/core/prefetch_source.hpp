#pragma once
// Reads another source on a thread of its own, up to `depth` batches ahead, so that the
// parsing and decoding of a recording overlap the estimation (efio_run --threads 2). The
// batches, their order and the errors are the inner source's: an exception it throws is
// rethrown by next() after the batches before it, and dropped() counts what it had
// dropped by the batch last returned, not by the one it is reading ahead.
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include "efio/core/error.hpp"
#include "efio/core/source.hpp"

namespace efio {

class PrefetchSource final : public Source {
 public:
  explicit PrefetchSource(std::unique_ptr<Source> inner, std::size_t depth = 4) : inner_(std::move(inner)), depth_(depth) {
    if (!inner_) throw ConfigError("PrefetchSource: no source");
    if (depth_ == 0) throw ConfigError("PrefetchSource: depth must be at least 1");
    info_ = inner_->info();
    reader_ = std::thread([this] { read(); });
  }
  PrefetchSource(const PrefetchSource&) = delete;
  PrefetchSource& operator=(const PrefetchSource&) = delete;

  /// Stops the reader (after the batch it is reading, if any) and joins it.
  ~PrefetchSource() override {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    room_.notify_all();
    reader_.join();
  }

  const SourceInfo& info() const override { return info_; }
  DropCounts dropped() const override { return dropped_; }

  std::optional<Batch> next() override {
    if (error_) std::rethrow_exception(error_);
    if (ended_) return std::nullopt;
    Entry e;
    {
      std::unique_lock lock(mutex_);
      ready_.wait(lock, [&] { return !queue_.empty(); });
      e = std::move(queue_.front());
      queue_.pop_front();
    }
    room_.notify_one();
    dropped_ = e.dropped;
    if (e.error) {
      error_ = e.error;
      std::rethrow_exception(error_);
    }
    ended_ = !e.batch;
    return std::move(e.batch);
  }

 private:
  struct Entry {
    std::optional<Batch> batch;  // nullopt with no error: the end of the data
    DropCounts dropped;
    std::exception_ptr error;
  };

  void read() {
    for (;;) {
      Entry e;
      try {
        e.batch = inner_->next();
      } catch (...) {
        e.error = std::current_exception();
      }
      e.dropped = inner_->dropped();
      const bool last = !e.batch;
      {
        std::unique_lock lock(mutex_);
        room_.wait(lock, [&] { return stop_ || queue_.size() < depth_; });
        if (stop_) return;
        queue_.push_back(std::move(e));
      }
      ready_.notify_one();
      if (last) return;
    }
  }

  std::unique_ptr<Source> inner_;  // used by the reader thread only, once it runs
  std::size_t depth_;
  SourceInfo info_;
  std::mutex mutex_;
  std::condition_variable ready_, room_;
  std::deque<Entry> queue_;
  bool stop_ = false;
  // The consumer's side.
  DropCounts dropped_;
  std::exception_ptr error_;
  bool ended_ = false;
  std::thread reader_;  // last: started once everything above exists
};

}  // namespace efio
