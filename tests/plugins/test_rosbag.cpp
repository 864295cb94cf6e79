#include <catch2/catch.hpp>

#include <cstring>
#include <fstream>

#include <opencv2/core.hpp>

#include "efio/core/memory_source.hpp"
#include "efio/plugins/ecd/ecd_source.hpp"
#include "efio/plugins/ecd/ecd_writer.hpp"
#include "efio/plugins/rosbag/rosbag_source.hpp"
#include "efio/plugins/rosbag/rosbag_writer.hpp"
#include "../test_helpers.hpp"
#include "fixtures.hpp"
#include "bag_fixtures.hpp"

using efio::Batch;
using efio::readAll;
using efio::test::littleEndian;
using efio::test::packet;
using efio::test::checkSame;
using efio::test::slurp;
using efio::test::smallSequence;
using efio::test::writeSliced;
using efio::bag::RosbagSource;
using efio::bag::RosbagWriter;
namespace fs = std::filesystem;

namespace {

std::string writeBag(const fs::path& dir, const Batch& all) {
  const auto path = (dir / "seq.bag").string();
  RosbagWriter writer(path, 240, 180);
  writeSliced(writer, all);
  writer.close();
  return path;
}

}  // namespace

TEST_CASE("the same sequence as ECD text and as a bag reads back identically through both plugins", "[rosbag]") {
  const Batch original = smallSequence();
  const auto dir = efio::test::scratchDir("rosbag-roundtrip");
  {
    efio::ecd::EcdWriter ecd(dir / "ecd");
    writeSliced(ecd, original);
  }
  const auto bag_path = writeBag(dir, original);
  efio::ecd::EcdSource ecd(dir / "ecd");
  RosbagSource bag(bag_path);
  CHECK(bag.info().width == 240);
  CHECK(bag.info().height == 180);
  CHECK(bag.info().has_events);
  CHECK(bag.info().has_imu);
  CHECK(bag.info().has_frames);
  CHECK(bag.info().has_ground_truth);
  const Batch from_ecd = readAll(ecd), from_bag = readAll(bag);
  checkSame(from_ecd, original);
  checkSame(from_bag, original);
}

TEST_CASE("colour images in a bag become grey (the DAVIS346 colour case)", "[rosbag]") {
  const auto dir = efio::test::scratchDir("rosbag-colour");
  const auto path = (dir / "colour.bag").string();
  {
    RosbagWriter w(path, 4, 2);
    Batch events;
    events.events.push_back({1'000'000'000, 1, 1, true});
    w.write(events);
    for (const std::string encoding : {"rgb8", "bgr8"}) {
      efio::bag::ImageMsg m;
      m.header.stamp = encoding == "rgb8" ? 1'001'000'000 : 1'002'000'000;
      m.width = 4;
      m.height = 2;
      m.encoding = encoding;
      m.step = 12;
      m.data.assign(24, 0);
      m.data[0] = 255;  // the first pixel: pure red (rgb8) or pure blue (bgr8)
      w.writeMessage("/dvs/image_raw", efio::bag::kImageType, m.header.stamp, efio::bag::encode(m));
    }
  }
  RosbagSource source(path);
  const Batch all = readAll(source);
  REQUIRE(all.frames.size() == 2);
  CHECK(all.frames[0].image.type() == CV_8UC1);
  CHECK(all.frames[0].image.at<std::uint8_t>(0, 0) == 76);  // 0.299 * 255 (red)
  CHECK(all.frames[1].image.at<std::uint8_t>(0, 0) == 29);  // 0.114 * 255 (blue)
  CHECK(all.frames[0].image.at<std::uint8_t>(1, 3) == 0);
}

TEST_CASE("bad bags give a clear error naming the bag and topic", "[rosbag]") {
  const auto dir = efio::test::scratchDir("rosbag-bad");
  SECTION("an events topic asked for that the bag lacks (a real Prophesee-driver bag)") {
    const fs::path real = efio::test::sourcePath("../shared/reference/real-data/rosbag-event-packet/test_events_1.bag");
    if (!fs::exists(real)) {
      WARN("real-data bag not found beside the checkout; skipped");
      return;
    }
    efio::bag::RosbagOptions o;
    o.topics.events = "/dvs/events";
    CHECK_THROWS_WITH(RosbagSource(real, o), real.string() + ": no topic '/dvs/events' with events; topics in the bag: "
                                                             "/event_camera/events (event_camera_msgs/EventPacket)");
    o.topics = {};
    o.topics.imu = "/imu";
    CHECK_THROWS_WITH(RosbagSource(real, o),
                      real.string() + ": no topic '/imu'; topics in the bag: /event_camera/events (event_camera_msgs/EventPacket)");
  }
  SECTION("a bag without any events topic") {
    const auto path = (dir / "imu-only.bag").string();
    {
      RosbagWriter w(path, 240, 180);
      efio::bag::ImuMsg m;
      m.header.stamp = 1'000'000'000;
      w.writeMessage("/imu/data", efio::bag::kImuType, m.header.stamp, efio::bag::encode(m));
    }
    CHECK_THROWS_WITH(RosbagSource(path), path + ": no topic with events (dvs_msgs/EventArray or event_camera_msgs/EventPacket); "
                                                 "topics in the bag: /imu/data (sensor_msgs/Imu)");
  }
  SECTION("a truncated bag") {
    const auto full = writeBag(dir, smallSequence());
    const std::string bytes = slurp(full);
    const auto cut = (dir / "cut.bag").string();
    std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
    CHECK_THROWS_WITH(readAll(*std::make_unique<RosbagSource>(cut)),
                      Catch::StartsWith(cut + ": cannot read ROS bag (truncated or corrupt?): "));
  }
  SECTION("an index entry that points inside a record (rosbag_storage would read past its buffer: found by fuzz_rosbag)") {
    const auto full = writeBag(dir, smallSequence());
    std::string bytes = slurp(full);
    const auto u32 = [&](std::size_t at) {
      std::uint32_t v;
      std::memcpy(&v, bytes.data() + at, 4);
      return v;
    };
    // The first index data record (op 0x04) after the bag's first chunk.
    std::size_t at = 13, entries = 0;
    while (at + 4 <= bytes.size()) {
      const std::uint32_t header_len = u32(at);
      const std::string_view header(bytes.data() + at + 4, header_len);
      const std::size_t data_at = at + 4 + header_len;
      if (header.find(std::string_view("op=\x04", 4)) != std::string_view::npos) {
        entries = data_at + 4;
        break;
      }
      at = data_at + 4 + u32(data_at);
    }
    REQUIRE(entries > 0);
    const std::uint32_t moved = u32(entries + 8) + 1;  // the first entry's message offset, one byte on
    std::memcpy(bytes.data() + entries + 8, &moved, 4);
    std::ofstream(full, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    CHECK_THROWS_WITH(RosbagSource(full), full + ": cannot read ROS bag (truncated or corrupt?): byte " + std::to_string(entries) +
                                              ": index entry at byte " + std::to_string(moved) + " of its chunk, where no message begins");
  }
  SECTION("a corrupt record length (rosbag_storage would allocate 4 GiB: found by fuzz_rosbag)") {
    const auto full = writeBag(dir, smallSequence());
    std::fstream f(full, std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(13);  // the bag header record's header length, after "#ROSBAG V2.0\n"
    const unsigned char huge[4] = {0x00, 0xFF, 0xFF, 0xFF};
    f.write(reinterpret_cast<const char*>(huge), 4);
    f.close();
    CHECK_THROWS_WITH(RosbagSource(full), full + ": cannot read ROS bag (truncated or corrupt?): byte 13: record header length "
                                                 "4294967040 beyond the end of the file");
  }
  SECTION("an index position or chunk position where no record begins (rosbag_storage would allocate 4 GiB: found by fuzz_rosbag)") {
    for (const std::string field : {"index_pos=", "chunk_pos="}) {
      const auto full = writeBag(dir, smallSequence());
      std::string bytes = slurp(full);
      const std::size_t at = bytes.find(field);  // the first such field: the bag header's, the first chunk info's
      REQUIRE(at != std::string::npos);
      std::uint64_t pos;
      std::memcpy(&pos, bytes.data() + at + field.size(), 8);
      ++pos;  // one byte into the record it named
      std::memcpy(bytes.data() + at + field.size(), &pos, 8);
      std::ofstream(full, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      const std::string expected = field == "index_pos=" ? "byte 13: index position " + std::to_string(pos) + ", where no record begins"
                                                         : "chunk info for byte " + std::to_string(pos) + ", where no chunk begins";
      CHECK_THROWS_WITH(RosbagSource(full), Catch::StartsWith(full + ": cannot read ROS bag (truncated or corrupt?): byte ") &&
                                                Catch::EndsWith(expected));
    }
  }
  SECTION("a first line rosbag_storage would take for a bag's (found by fuzz_rosbag)") {
    const auto full = writeBag(dir, smallSequence());
    std::fstream f(full, std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(5);
    f.write("\277\273", 2);  // "#ROSB\277\273 V2.0"
    f.close();
    CHECK_THROWS_WITH(RosbagSource(full), full + ": not a ROS bag of version 2.0 (the first line is not '#ROSBAG V2.0')");
  }
  SECTION("a connection record whose data (a header rosbag_storage parses) overruns itself (found by fuzz_rosbag)") {
    const auto bad = efio::test::sourcePath("tests/fuzz/corpus/rosbag/connection_header_overflow.bag");
    CHECK_THROWS_WITH(RosbagSource(bad), bad + ": cannot read ROS bag (truncated or corrupt?): byte 5490: header field of 8224 bytes "
                                               "beyond its header");
  }
  SECTION("a topic of the wrong type") {
    const auto path = (dir / "wrong.bag").string();
    {
      RosbagWriter w(path, 240, 180);
      efio::bag::ImuMsg m;
      m.header.stamp = 1'000'000'000;
      w.writeMessage("/dvs/events", efio::bag::kImuType, m.header.stamp, efio::bag::encode(m));
    }
    CHECK_THROWS_WITH(RosbagSource(path), path + ": topic '/dvs/events' has type sensor_msgs/Imu, expected dvs_msgs/EventArray or "
                                                 "event_camera_msgs/EventPacket");
  }
  SECTION("a truncated message, an event outside the sensor, time going backwards") {
    const auto path = (dir / "messages.bag").string();
    {
      RosbagWriter w(path, 240, 180);
      Batch b;
      b.events = {{1'000'000'000, 1, 1, true}};
      w.write(b);
      b.events = {{1'100'000'000, 250, 1, true}};  // x outside 240
      w.write(b);
      efio::bag::ImuMsg imu;
      imu.header.stamp = 1'050'000'000;
      auto bytes = efio::bag::encode(imu);
      bytes.resize(bytes.size() - 10);
      w.writeMessage("/dvs/imu", efio::bag::kImuType, imu.header.stamp, bytes);
    }
    RosbagSource source(path);
    CHECK_THROWS_WITH(readAll(source), path + ": topic '/dvs/imu' message 0: message truncated");
  }
  SECTION("an event outside the sensor") {
    const auto path = (dir / "outside.bag").string();
    {
      RosbagWriter w(path, 240, 180);
      Batch b;
      b.events = {{1'000'000'000, 1, 1, true}, {1'000'000'100, 250, 1, true}};
      w.write(b);
    }
    RosbagSource source(path);
    CHECK_THROWS_WITH(readAll(source), path + ": topic '/dvs/events' message 0: event (250, 1) outside the 240x180 sensor");
  }
  SECTION("IMU time going backwards, then tolerated") {
    const auto path = (dir / "backwards.bag").string();
    {
      RosbagWriter w(path, 240, 180);
      Batch b;
      b.events = {{1'000'000'000, 1, 1, true}};
      b.imu = {{1'000'000'000, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
      w.write(b);
      efio::bag::ImuMsg imu;
      imu.header.stamp = 999'000'000;  // stamped earlier, recorded later
      w.writeMessage("/dvs/imu", efio::bag::kImuType, 1'010'000'000, efio::bag::encode(imu));
    }
    {
      RosbagSource source(path);
      CHECK_THROWS_WITH(readAll(source), path + ": topic '/dvs/imu' message 1: timestamp 0.999000000 s is before the "
                                                "previous one at 1.000000000 s");
    }
    efio::bag::RosbagOptions o;
    o.tolerate_disorder = true;
    RosbagSource source(path, o);
    CHECK(readAll(source).imu.size() == 1);
    CHECK(source.dropped().imu == 1);
  }
}

namespace {

void writePackets(const std::string& path, const std::string& topic, const std::vector<efio::bag::EventPacketMsg>& packets) {
  RosbagWriter w(path, 640, 480);
  for (const auto& m : packets) w.writeMessage(topic, efio::bag::kEventPacketType, m.header.stamp, efio::bag::encode(m));
}

}  // namespace

TEST_CASE("event_camera_msgs/EventPacket in evt3 and mono, on the bag's clock, its topic found by type", "[rosbag]") {
  const auto dir = efio::test::scratchDir("rosbag-packets");
  const efio::Timestamp stamp = 5'000'000'000;
  SECTION("evt3: the decoder's state carries across packets; triggers apart") {
    const std::uint64_t t0 = 0x123456;  // µs of sensor time
    const auto path = (dir / "evt3.bag").string();
    {
      RosbagWriter w(path, 640, 480);
      const std::vector<efio::bag::EventPacketMsg> packets = {
          packet(stamp, "evt3", littleEndian({0x8123, 0x6456, 0x0002, 0x2803, 0xA001})),  // t0, y 2, (3, 2) ON, trigger
          packet(stamp + 10'000'000, "evt3", littleEndian({0x64BA, 0x2004})),               // t0 + 100 µs, (4, 2) OFF
      };
      for (const auto& m : packets) w.writeMessage("/event_camera/events", efio::bag::kEventPacketType, m.header.stamp, efio::bag::encode(m));
      efio::bag::ImuMsg imu;
      imu.header.stamp = stamp;
      w.writeMessage("/imu/data", efio::bag::kImuType, imu.header.stamp, efio::bag::encode(imu));
    }
    RosbagSource source(path);
    CHECK(source.topics().events == "/event_camera/events");
    CHECK(source.topics().imu == "/imu/data");
    CHECK(source.topics().image.empty());
    CHECK(source.info().width == 640);
    CHECK(source.info().height == 480);
    const auto batch = source.next();
    REQUIRE(batch);
    CHECK(batch->events == efio::EventArray{{stamp, 3, 2, true}, {stamp + 100'000, 4, 2, false}});
    CHECK(batch->imu.size() == 1);
    CHECK(source.triggers() == std::vector<efio::io::ExternalTrigger>{{stamp, true, 0}});
    CHECK(source.packetCounts().packets == 2);
    CHECK(source.packetCounts().clock_offset == stamp - static_cast<efio::Timestamp>(t0 * 1000));
    CHECK(source.packetCounts().evt3.triggers_rising == 1);
    CHECK_FALSE(source.next());
  }
  SECTION("mono: 64-bit events, time since time_base") {
    const auto path = (dir / "mono.bag").string();
    const auto event = [](std::uint64_t dt, std::uint64_t x, std::uint64_t y, bool on) {
      const std::uint64_t w = (std::uint64_t{on} << 63) | (y << 48) | (x << 32) | dt;
      std::vector<std::uint8_t> b;
      for (int k = 0; k < 8; ++k) b.push_back(static_cast<std::uint8_t>(w >> (8 * k)));
      return b;
    };
    auto bytes = event(1000, 639, 479, true);
    const auto second = event(3500, 1, 2, false);
    bytes.insert(bytes.end(), second.begin(), second.end());
    auto m = packet(stamp, "mono", bytes);
    m.time_base = 7'000'000'000;
    writePackets(path, "/events", {m});
    RosbagSource source(path);
    CHECK(readAll(source).events == efio::EventArray{{stamp, 639, 479, true}, {stamp + 2500, 1, 2, false}});
  }
  SECTION("libcaer: libcaer's polarity events, µs since time_base rolling over inside a packet, invalid ones skipped") {
    const auto path = (dir / "libcaer.bag").string();
    std::vector<std::uint8_t> bytes;
    const auto event = [&](std::uint32_t x, std::uint32_t y, bool on, bool valid, std::uint32_t us) {
      const std::uint32_t data = x << 17 | y << 2 | std::uint32_t{on} << 1 | std::uint32_t{valid};
      for (const std::uint32_t v : {data, us})
        for (int k = 0; k < 4; ++k) bytes.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
    };
    const std::uint32_t top = 0x7FFFFFF0u;  // 16 µs before the 31-bit time rolls over
    event(345, 259, true, true, top);
    event(7, 8, false, false, top + 5);  // invalid: skipped
    event(0, 0, false, true, 4);         // after the roll-over: 2^31 + 4 µs
    auto m = packet(stamp, "libcaer", bytes);
    m.time_base = 2'000'000'000;
    writePackets(path, "/events", {m});
    RosbagSource source(path);
    const efio::Timestamp second = stamp + ((std::int64_t{1} << 31) + 4 - top) * 1000;
    CHECK(readAll(source).events == efio::EventArray{{stamp, 345, 259, true}, {second, 0, 0, false}});
    CHECK(source.packetCounts().libcaer_invalid == 1);
  }
  SECTION("bad packets: exact errors") {
    const auto path = (dir / "bad.bag").string();
    const auto fails = [&](const efio::bag::EventPacketMsg& m, const std::string& what) {
      writePackets(path, "/events", {m});
      RosbagSource source(path);
      CHECK_THROWS_WITH(readAll(source), path + ": topic '/events' message 0: " + what);
    };
    fails(packet(stamp, "libcaer_raw", {0, 0}), "event encoding 'libcaer_raw' is not supported (efio reads evt3, libcaer_cmp, libcaer and mono)");
    fails(packet(stamp, "libcaer", {1, 2, 3}), "libcaer packet of 3 bytes, not a whole number of 8-byte events");
    fails(packet(stamp, "libcaer", {1, 0, 0, 0, 0, 0, 0, 0x80}), "libcaer event 0: negative timestamp");
    fails(packet(stamp, "evt3", {0x12, 0x80, 0x56}), "evt3 packet of 3 bytes, not a whole number of 16-bit words");
    fails(packet(stamp, "evt3", littleEndian({0x8000, 0x6000, 0x9000})), "word 2: type 0x9 is not an EVT 3.0 word (is the data EVT 3.0?)");
    fails(packet(stamp, "mono", {1, 2, 3}), "mono packet of 3 bytes, not a whole number of 8-byte events");
    auto big = packet(stamp, "evt3", {});
    big.is_bigendian = 1;
    fails(big, "big-endian event packets are not supported");
    auto truncated = efio::bag::encode(packet(stamp, "evt3", {0, 0x80, 0, 0x60}));
    truncated.resize(truncated.size() - 1);
    {
      RosbagWriter w(path, 640, 480);
      w.writeMessage("/events", efio::bag::kEventPacketType, stamp, truncated);
    }
    RosbagSource source(path);
    CHECK_THROWS_WITH(readAll(source), path + ": topic '/events' message 0: message truncated");
  }
  SECTION("two topics with events: choose one") {
    const auto path = (dir / "two.bag").string();
    {
      RosbagWriter w(path, 640, 480);
      for (const char* topic : {"/left/events", "/right/events"})
        w.writeMessage(topic, efio::bag::kEventPacketType, stamp, efio::bag::encode(packet(stamp, "evt3", {})));
    }
    CHECK_THROWS_WITH(RosbagSource(path), path + ": several topics of type dvs_msgs/EventArray or event_camera_msgs/EventPacket "
                                                 "(/left/events, /right/events): choose one with --events-topic");
    efio::bag::RosbagOptions o;
    o.topics.events = "/right/events";
    CHECK(RosbagSource(path, o).topics().events == "/right/events");
  }
}

TEST_CASE("the real Prophesee-driver bag (evt3 packets) decodes to the upstream decoder's counts", "[rosbag][real-data]") {
  const fs::path real = efio::test::sourcePath("../shared/reference/real-data/rosbag-event-packet/test_events_1.bag");
  if (!fs::exists(real)) {
    WARN("real-data bag not found beside the checkout; skipped");
    return;
  }
  RosbagSource source(real);
  CHECK(source.info().width == 640);
  CHECK(source.info().height == 480);
  CHECK_FALSE(source.info().has_imu);
  const auto c = efio::test::countRealBag(source);
  efio::test::checkTestEvents1(c);
  CHECK(source.packetCounts().evt3.cd() == c.events);
}
