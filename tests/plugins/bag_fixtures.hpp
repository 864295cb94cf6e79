#pragma once
// Fixtures of the ROS 1 and ROS 2 bag tests: an event packet, and counting the events and
// triggers of the real recordings (real-data/rosbag-event-packet, rosbag2-event-packet) as
// their upstream tests count them.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "efio/plugins/rosmsg/message_decoder.hpp"

namespace efio::test {

/// A file's bytes (a bag to corrupt, a file to compress).
inline std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// An event_camera_msgs/EventPacket of a 640x480 sensor.
inline bag::EventPacketMsg packet(Timestamp stamp, const std::string& encoding, std::vector<std::uint8_t> events) {
  bag::EventPacketMsg m;
  m.header.stamp = stamp;
  m.width = 640;
  m.height = 480;
  m.encoding = encoding;
  m.events = std::move(events);
  return m;
}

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

/// The upstream counts of the Prophesee-driver recording `test_events_1`, the same in its
/// ROS 1 and ROS 2 bags: ros-event-camera/event_camera_py's tests/test_1.py decodes 218 291
/// OFF, 125 183 ON, 2 078 triggers of edge 0 and the sum of all the times. It also states
/// 2 078 of edge 1 but never checks them (its falling check compares the rising count); the
/// sum it does check holds only with 2 079 here.
inline void checkTestEvents1(const RealBagCounts& c) {
  CHECK(c.off == 218291);
  CHECK(c.on == 125183);
  CHECK(c.falling == 2078);
  CHECK(c.rising == 2079);
  CHECK(c.sum_us == 2885601049874u);
}

}  // namespace efio::test
