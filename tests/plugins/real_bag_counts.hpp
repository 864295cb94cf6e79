#pragma once
// Counting the events and triggers of the real Prophesee-driver recording
// (real-data/rosbag-event-packet, rosbag2-event-packet), as its upstream tests count them.
#include <cstdint>
#include <vector>

#include <catch2/catch.hpp>

#include "efio/plugins/rosmsg/message_decoder.hpp"

namespace efio::test {

struct RealBagCounts {
  std::uint64_t on = 0, off = 0, rising = 0, falling = 0;
  std::uint64_t sum_us = 0;  ///< of the sensor times of all events and triggers, as upstream sums them
  std::uint64_t events = 0;
};

/// Reads a bag source (RosbagSource or Ros2BagSource) to the end.
template <class BagSource>
RealBagCounts countRealBag(BagSource& source) {
  RealBagCounts c;
  std::vector<Timestamp> times;  // of the events and triggers, on the bag's clock
  while (auto b = source.next()) {
    for (const auto& e : b->events) {
      ++(e.polarity ? c.on : c.off);
      times.push_back(e.t);
    }
    c.events += b->events.size();
    for (const auto& t : source.triggers()) {
      ++(t.rising ? c.rising : c.falling);
      times.push_back(t.t);
    }
  }
  REQUIRE(source.packetCounts().clock_offset);
  const Duration offset = *source.packetCounts().clock_offset;
  for (const Timestamp t : times) {
    REQUIRE((t - offset) % 1000 == 0);
    c.sum_us += static_cast<std::uint64_t>((t - offset) / 1000);
  }
  return c;
}

}  // namespace efio::test
