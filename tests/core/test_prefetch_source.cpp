// PrefetchSource: the inner source's batches, in order, its errors where they happened,
// its drop counts as of the batch returned, and no hang when given up early.
#include "efio/core/prefetch_source.hpp"

#include <catch2/catch.hpp>

#include <atomic>
#include <limits>

#include "efio/core/memory_source.hpp"

using namespace efio;

namespace {

// Batch k holds one event at k ms; dropped().events counts the batches made so far. It
// throws at batch `fail_at`, and never ends when `endless`.
class Counting final : public Source {
 public:
  Counting(std::size_t n, std::size_t fail_at, std::atomic<std::size_t>* made = nullptr) : n_(n), fail_at_(fail_at), made_(made) {
    info_.name = "counting";
    info_.has_events = true;
  }
  const SourceInfo& info() const override { return info_; }
  DropCounts dropped() const override { return {.events = k_}; }
  std::optional<Batch> next() override {
    if (k_ == fail_at_) throw FileError("events.txt", 12, "not a number where 't x y p' expects one");
    if (k_ == n_) return std::nullopt;
    Batch b;
    b.events.push_back({milliseconds(static_cast<std::int64_t>(k_)), 1, 2, true});
    ++k_;
    if (made_) ++*made_;
    return b;
  }

 private:
  SourceInfo info_;
  std::size_t n_, fail_at_, k_ = 0;
  std::atomic<std::size_t>* made_;
};

constexpr std::size_t kNever = std::numeric_limits<std::size_t>::max();

}  // namespace

TEST_CASE("a prefetched source gives the inner source's batches in order", "[core][prefetch]") {
  Batch all;
  for (int i = 0; i < 5000; ++i) all.events.push_back({microseconds(97 * i), static_cast<std::uint16_t>(i % 240), 3, i % 3 == 0});
  for (int i = 0; i < 480; ++i) all.imu.push_back({milliseconds(i), Eigen::Vector3d(0, 0, 9.81), Eigen::Vector3d::Zero()});
  MemorySource direct(SourceInfo{"mem"}, all, milliseconds(20));
  PrefetchSource prefetched(std::make_unique<MemorySource>(SourceInfo{"mem"}, all, milliseconds(20)), 2);
  CHECK(prefetched.info().name == "mem");
  CHECK(prefetched.info().has_events);
  std::size_t batches = 0;
  for (;;) {
    auto a = direct.next();
    auto b = prefetched.next();
    REQUIRE(a.has_value() == b.has_value());
    if (!a) break;
    ++batches;
    REQUIRE(a->events.size() == b->events.size());
    REQUIRE(a->imu.size() == b->imu.size());
    for (std::size_t i = 0; i < a->events.size(); ++i) CHECK((a->events[i].t == b->events[i].t && a->events[i].x == b->events[i].x));
  }
  CHECK(batches == 25);               // 485 ms of data in 20 ms batches
  CHECK_FALSE(prefetched.next());     // and it stays ended
}

TEST_CASE("a prefetched source rethrows the inner source's error after the batches before it", "[core][prefetch]") {
  PrefetchSource s(std::make_unique<Counting>(10, 3));
  for (int k = 0; k < 3; ++k) {
    const auto b = s.next();
    REQUIRE(b);
    CHECK(b->events.front().t == milliseconds(k));
    CHECK(s.dropped().events == static_cast<std::size_t>(k + 1));  // as of this batch, not the reader's
  }
  CHECK_THROWS_WITH(s.next(), "events.txt:12: not a number where 't x y p' expects one");
  CHECK_THROWS_AS(s.next(), FileError);  // again on every call
}

TEST_CASE("a prefetched source reads at most depth batches ahead and stops when given up", "[core][prefetch]") {
  std::atomic<std::size_t> made = 0;
  {
    PrefetchSource s(std::make_unique<Counting>(kNever, kNever, &made), 3);
    REQUIRE(s.next());
    // The reader fills the queue (3) and holds one more batch it cannot queue: 1 + 3 + 1.
    for (int i = 0; i < 2000 && made < 5; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    CHECK(made == 5);
  }  // an endless source: the destructor must not wait for its end
  CHECK(made == 5);
}
