#include <catch2/catch.hpp>

#include "efio/core/event_buffer.hpp"

using efio::Event;
using efio::EventBuffer;

namespace {
std::vector<Event> ramp(efio::Timestamp t0, int n) {
  std::vector<Event> events;
  for (int i = 0; i < n; ++i)
    events.push_back({t0 + i * 10, static_cast<std::uint16_t>(i % 240), static_cast<std::uint16_t>(i % 180), i % 2 == 0});
  return events;
}
}  // namespace

TEST_CASE("EventBuffer keeps the newest events within its bound", "[event_buffer]") {
  EventBuffer buffer(100);
  const auto events = ramp(0, 1000);
  for (std::size_t i = 0; i < events.size(); i += 7)
    buffer.push(std::span<const Event>(events).subspan(i, std::min<std::size_t>(7, events.size() - i)));
  REQUIRE(buffer.size() == 100);
  CHECK(buffer.all().front() == events[900]);
  CHECK(buffer.all().back() == events[999]);
}

TEST_CASE("EventBuffer slices by time and by count without copying", "[event_buffer]") {
  EventBuffer buffer(1000);
  const auto events = ramp(1000, 500);  // t = 1000, 1010, ..., 5990
  buffer.push(events);
  const auto slice = buffer.sliceTime(2000, 3000);
  REQUIRE(slice.size() == 100);
  CHECK(slice.front().t == 2000);
  CHECK(slice.back().t == 2990);
  CHECK(slice.data() >= buffer.all().data());  // a view into the buffer itself

  const auto last = buffer.lastBefore(3005, 50);
  REQUIRE(last.size() == 50);
  CHECK(last.back().t == 3000);
  CHECK(last.front().t == 2510);

  CHECK(buffer.lastBefore(1005, 50).size() == 1);  // fewer held than asked for
  CHECK(buffer.lastBefore(999, 50).empty());
  CHECK(buffer.sliceTime(7000, 8000).empty());
}

TEST_CASE("EventBuffer drops old events and rejects out-of-order input", "[event_buffer]") {
  EventBuffer buffer(1000);
  buffer.push(ramp(0, 100));
  buffer.dropBefore(500);
  CHECK(buffer.size() == 50);
  CHECK(buffer.all().front().t == 500);
  const Event early{10, 0, 0, true};
  CHECK_THROWS_WITH(buffer.push(early), "EventBuffer: events out of time order");
  CHECK_THROWS_AS(EventBuffer(0), efio::ConfigError);
}

TEST_CASE("EventBuffer memory does not grow with the number of events pushed", "[event_buffer]") {
  EventBuffer buffer(256);
  const auto chunk = ramp(0, 100);
  for (int k = 0; k < 200; ++k) {
    std::vector<Event> shifted = chunk;
    for (auto& e : shifted) e.t += k * 1000;
    buffer.push(shifted);
    REQUIRE(buffer.allocated() == 512);
  }
  CHECK(buffer.size() == 256);
  CHECK(buffer.all().back().t == 199 * 1000 + 990);
  CHECK(buffer.all().front().t == 197 * 1000 + 44 * 10);  // the 56 newest of chunk 197
}
