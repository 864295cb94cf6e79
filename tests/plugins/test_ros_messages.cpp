// The two byte layouts of the ROS messages (plugins/rosmsg/messages.hpp): sizes and
// offsets worked out by hand from the ROS 1 and CDR rules, a real ROS 2 message's header,
// and round trips.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "efio/plugins/rosmsg/messages.hpp"

using namespace efio::bag;

namespace {

std::vector<std::uint8_t> fromHex(const std::string& hex) {
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2) out.push_back(static_cast<std::uint8_t>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  return out;
}

std::uint32_t u32At(const std::vector<std::uint8_t>& b, std::size_t at) {
  return static_cast<std::uint32_t>(b[at]) | static_cast<std::uint32_t>(b[at + 1]) << 8 |
         static_cast<std::uint32_t>(b[at + 2]) << 16 | static_cast<std::uint32_t>(b[at + 3]) << 24;
}

}  // namespace

TEST_CASE("CDR aligns each field to its size from the end of the encapsulation header", "[rosmsg]") {
  ImuMsg imu;
  imu.header.stamp = 7'000'000'123;
  imu.header.frame_id = "dvs";
  imu.angular_velocity = {1, 2, 3};
  imu.linear_acceleration = {4, 5, 6};
  // sec, nanosec, length 4, "dvs\0": 16 bytes, so the doubles start aligned: 16 + 39 x 8.
  CHECK(encode<Wire::cdr>(imu).size() == 4 + 16 + 37 * 8);
  // "dvs2\0" ends at 17: 7 bytes of padding before the first double.
  imu.header.frame_id = "dvs2";
  const auto padded = encode<Wire::cdr>(imu);
  CHECK(padded.size() == 4 + 24 + 37 * 8);
  CHECK(padded[4 + 16] == 0);  // the string's NUL
  CHECK(decodeImu<Wire::cdr>(padded.data(), padded.size()).angular_velocity == imu.angular_velocity);
  CHECK(decodeImu<Wire::cdr>(padded.data(), padded.size()).linear_acceleration == imu.linear_acceleration);
  // ROS 1: seq, sec, nsec, length 4, "dvs2", then 37 doubles unpadded.
  CHECK(encode<Wire::ros1>(imu).size() == 16 + 4 + 37 * 8);

  EventArrayMsg a;
  a.header.frame_id = "dvs";
  a.events = {{1'000'000'002, 3, 4, true}, {2'000'000'005, 6, 7, false}};
  const auto cdr = encode<Wire::cdr>(a);
  // The second event's x follows the first's polarity at 41, aligned to 42; its seconds
  // are aligned from 46 to 48.
  REQUIRE(cdr.size() == 4 + 57);
  CHECK(cdr[4 + 42] == 6);
  CHECK(u32At(cdr, 4 + 48) == 2);
  CHECK(u32At(cdr, 4 + 52) == 5);
  CHECK(decodeEventArray<Wire::cdr>(cdr.data(), cdr.size()).events == a.events);
  CHECK(encode<Wire::ros1>(a).size() == 19 + 12 + 2 * 13);
}

TEST_CASE("the header of a real ROS 2 event_camera_msgs/msg/EventPacket decodes", "[rosmsg][real-data]") {
  // The first 68 bytes of message 1 of real-data/rosbag2-event-packet/test_events_1.db3, its
  // events' length (2048) replaced by 4 and two EVT 3.0 words appended.
  auto bytes = fromHex("000100004611E563D6A7FE12050000003032393300000000E00100008002000000000000D615000000000000"
                       "000000000000000005000000657674330000000004000000");
  REQUIRE(bytes.size() == 68);
  for (std::uint8_t b : {0xCF, 0x86, 0x00, 0x62}) bytes.push_back(b);
  const EventPacketMsg m = decodeEventPacket<Wire::cdr>(bytes.data(), bytes.size());
  CHECK(m.header.stamp == 1675956550LL * 1'000'000'000 + 0x12FEA7D6);
  CHECK(m.header.frame_id == "0293");
  CHECK(m.height == 480);
  CHECK(m.width == 640);
  CHECK(m.seq == 5590);
  CHECK(m.time_base == 0);
  CHECK(m.encoding == "evt3");
  CHECK(m.is_bigendian == 0);
  CHECK(m.events == std::vector<std::uint8_t>{0xCF, 0x86, 0x00, 0x62});
  // Our encoder writes the same bytes.
  CHECK(encode<Wire::cdr>(m) == bytes);
}

TEST_CASE("every message survives a round trip in both layouts", "[rosmsg]") {
  const auto check = [](auto wire) {
    constexpr Wire W = decltype(wire)::value;
    ImageMsg image;
    image.header = {9, 3'000'000'001, "cam"};
    image.height = 2;
    image.width = 3;
    image.encoding = "mono8";
    image.step = 3;
    image.data = {1, 2, 3, 4, 5, 6};
    const auto i = encode<W>(image);
    const ImageMsg back = decodeImage<W>(i.data(), i.size());
    CHECK(back.header.stamp == image.header.stamp);
    CHECK(back.header.frame_id == "cam");
    CHECK(back.header.seq == (W == Wire::ros1 ? 9u : 0u));  // ROS 2 headers have no seq
    CHECK(back.encoding == "mono8");
    CHECK(back.step == 3);
    CHECK(back.data == image.data);

    PoseStampedMsg pose;
    pose.header.stamp = 5;
    pose.position = {1.5, -2, 3};
    pose.orientation = Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5);
    const auto p = encode<W>(pose);
    const PoseStampedMsg pb = decodePoseStamped<W>(p.data(), p.size());
    CHECK(pb.position == pose.position);
    CHECK(pb.orientation.coeffs() == pose.orientation.coeffs());

    EventPacketMsg packet;
    packet.header.stamp = 11;
    packet.encoding = "mono";
    packet.time_base = 123456789012345ULL;
    packet.events = {1, 2, 3, 4, 5, 6, 7, 8};
    const auto e = encode<W>(packet);
    const EventPacketMsg eb = decodeEventPacket<W>(e.data(), e.size());
    CHECK(eb.time_base == packet.time_base);
    CHECK(eb.events == packet.events);
  };
  check(std::integral_constant<Wire, Wire::ros1>{});
  check(std::integral_constant<Wire, Wire::cdr>{});
}

TEST_CASE("bad CDR messages give exact errors", "[rosmsg]") {
  ImuMsg imu;
  imu.header.frame_id = "dvs";
  auto bytes = encode<Wire::cdr>(imu);
  SECTION("truncated") {
    bytes.resize(bytes.size() - 1);
    CHECK_THROWS_WITH(decodeImu<Wire::cdr>(bytes.data(), bytes.size()), "message truncated");
  }
  SECTION("big-endian CDR") {
    bytes[1] = 0;
    CHECK_THROWS_WITH(decodeImu<Wire::cdr>(bytes.data(), bytes.size()), "big-endian CDR is not supported");
  }
  SECTION("not CDR at all") {
    bytes[0] = 7;
    CHECK_THROWS_WITH(decodeImu<Wire::cdr>(bytes.data(), bytes.size()), "not a CDR message (encapsulation 7 1, expected 0 1)");
  }
  SECTION("a string without its NUL") {
    bytes[4 + 12 + 3] = 'x';
    CHECK_THROWS_WITH(decodeImu<Wire::cdr>(bytes.data(), bytes.size()), "CDR string without its terminating NUL");
  }
  SECTION("negative seconds") {
    bytes[4 + 3] = 0x80;
    CHECK_THROWS_WITH(decodeImu<Wire::cdr>(bytes.data(), bytes.size()), "negative time");
  }
  SECTION("an event count beyond the message") {
    EventArrayMsg a;
    auto ev = encode<Wire::cdr>(a);
    ev[ev.size() - 4] = 0xFF;  // the count, last field of an empty array
    CHECK_THROWS_WITH(decodeEventArray<Wire::cdr>(ev.data(), ev.size()), "message truncated (event array)");
  }
}
