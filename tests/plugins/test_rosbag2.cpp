#include <catch2/catch.hpp>

#include <sqlite3.h>
#include <zstd.h>

#include <fstream>

#include <opencv2/core.hpp>

#include "efio/core/memory_source.hpp"
#include "efio/plugins/ecd/ecd_source.hpp"
#include "efio/plugins/ecd/ecd_writer.hpp"
#include "efio/plugins/prophesee/raw_source.hpp"
#include "efio/plugins/rosbag2/rosbag2_source.hpp"
#include "efio/plugins/rosbag2/rosbag2_writer.hpp"
#include "../test_helpers.hpp"
#include "fixtures.hpp"
#include "bag_fixtures.hpp"

using efio::Batch;
using efio::readAll;
using efio::bag::Ros2BagSource;
using efio::bag::Ros2BagWriter;
using efio::bag::Wire;
using efio::test::littleEndian;
using efio::test::packet;
using efio::test::slurp;
namespace fs = std::filesystem;

namespace {

const fs::path kRealBags = efio::test::sourcePath("../shared/reference/real-data/rosbag2-event-packet");

void writeText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

}  // namespace

TEST_CASE("the same sequence as ECD text and as a ROS 2 bag reads back identically", "[rosbag2]") {
  const auto dir = efio::test::scratchDir("rosbag2-roundtrip");
  const Batch all = efio::test::smallSequence();
  {
    efio::ecd::EcdWriter w(dir / "ecd");
    efio::test::writeSliced(w, all);
  }
  efio::ecd::EcdSource ecd(dir / "ecd");
  const Batch from_ecd = readAll(ecd);
  // SQLite, and MCAP with its chunks stored, LZ4- or Zstd-compressed; small chunks, so that
  // the streams cross chunk boundaries.
  const std::vector<std::pair<std::string, std::string>> storages = {{"sqlite3", ""}, {"mcap", ""}, {"mcap", "lz4"}, {"mcap", "zstd"}};
  for (const auto& [storage, compression] : storages) {
    INFO(storage << " " << compression);
    const std::string name = storage + compression;
    {
      Ros2BagWriter w(dir / name, 240, 180, {storage, compression, efio::bag::kEcdTopics, 64 * 1024});
      efio::test::writeSliced(w, all);
    }
    const fs::path file = dir / name / (name + (storage == "mcap" ? "_0.mcap" : "_0.db3"));
    CHECK(fs::is_regular_file(dir / name / "metadata.yaml"));
    REQUIRE(fs::is_regular_file(file));
    for (const fs::path& path : {dir / name, file}) {  // the folder, or its file alone
      Ros2BagSource bag(path);
      CHECK(bag.info().width == 240);
      CHECK(bag.info().height == 180);
      CHECK(bag.info().has_events);
      CHECK(bag.info().has_imu);
      CHECK(bag.info().has_frames);
      CHECK(bag.info().has_ground_truth);
      CHECK(bag.topics().events == "/dvs/events");
      CHECK(bag.storage() == storage);
      const Batch from_bag = readAll(bag);
      efio::test::checkSame(from_bag, all);
      efio::test::checkSame(from_bag, from_ecd);
    }
  }
}

TEST_CASE("the real ROS 2 bag of the Prophesee-driver recording gives the upstream counts", "[rosbag2][real-data]") {
  const fs::path folder = kRealBags / "test_events_1";
  if (!fs::exists(folder)) {
    WARN("real-data bag not found beside the checkout; skipped");
    return;
  }
  // The folder through metadata.yaml, and the SQLite file alone: the same events as the
  // ROS 1 bag of this recording (test_rosbag.cpp).
  for (const fs::path& path : {folder, folder / "test_events_1.db3"}) {
    Ros2BagSource source(path);
    CHECK(source.info().width == 640);
    CHECK(source.info().height == 480);
    CHECK(source.topics().events == "/event_camera/events");
    CHECK_FALSE(source.info().has_imu);
    const auto c = efio::test::countRealBag(source);
    efio::test::checkTestEvents1(c);
    CHECK(source.packetCounts().packets == 517);
    CHECK(source.packetCounts().evt3.cd() == c.events);
  }
}

TEST_CASE("the real bag's EVT 3.0 packets, one after another in a Prophesee RAW file, give the upstream counts",
          "[rosbag2][prophesee][real-data]") {
  const fs::path db = kRealBags / "test_events_1" / "test_events_1.db3";
  if (!fs::exists(db)) {
    WARN("real-data bag not found beside the checkout; skipped");
    return;
  }
  // The packets' bytes in recording order, as the camera's stream: the RAW reader decodes
  // them with the same EVT 3.0 decoder, in its own reads of 1 MiB, across packet boundaries.
  const fs::path raw = efio::test::scratchDir("rosbag2-raw") / "test_events_1.raw";
  {
    std::ofstream out(raw, std::ios::binary);
    out << "% camera_integrator_name Prophesee\n% format EVT3;height=480;width=640\n% end\n";
    sqlite3* handle = nullptr;
    REQUIRE(sqlite3_open_v2(db.string().c_str(), &handle, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK);
    sqlite3_stmt* read = nullptr;
    REQUIRE(sqlite3_prepare_v2(handle,
                               "SELECT m.data FROM messages m JOIN topics t ON m.topic_id = t.id WHERE t.name = "
                               "'/event_camera/events' ORDER BY m.timestamp",
                               -1, &read, nullptr) == SQLITE_OK);
    int packets = 0;
    while (sqlite3_step(read) == SQLITE_ROW) {
      const auto* bytes = static_cast<const std::uint8_t*>(sqlite3_column_blob(read, 0));
      const auto packet = efio::bag::decodeEventPacket<efio::bag::Wire::cdr>(bytes, static_cast<std::size_t>(sqlite3_column_bytes(read, 0)));
      REQUIRE(packet.encoding == "evt3");
      out.write(reinterpret_cast<const char*>(packet.events.data()), static_cast<std::streamsize>(packet.events.size()));
      ++packets;
    }
    sqlite3_finalize(read);
    sqlite3_close(handle);
    CHECK(packets == 517);
  }
  efio::prophesee::RawSource source(raw);
  efio::test::RealBagCounts c;
  while (auto b = source.next()) {
    for (const auto& e : b->events) {
      ++(e.polarity ? c.on : c.off);
      c.sum_us += static_cast<std::uint64_t>(e.t / 1000);  // sensor time, as upstream sums it
    }
    for (const auto& t : source.triggers()) {
      ++(t.rising ? c.rising : c.falling);
      c.sum_us += static_cast<std::uint64_t>(t.t / 1000);
    }
  }
  efio::test::checkTestEvents1(c);
}

TEST_CASE("the real ROS 2 bag in MCAP of an iniVation camera (libcaer_cmp) gives the upstream counts", "[rosbag2][real-data]") {
  const fs::path folder = kRealBags / "test_events_2";
  if (!fs::exists(folder)) {
    WARN("real-data bag not found beside the checkout; skipped");
    return;
  }
  for (const fs::path& path : {folder, folder / "test_events_2_0.mcap"}) {
    Ros2BagSource source(path);
    CHECK(source.storage() == "mcap");
    CHECK(source.info().width == 346);
    CHECK(source.info().height == 260);
    const auto c = efio::test::countRealBag(source);
    // ros-event-camera/event_camera_py's tests/test_2.py: 360 223 OFF, 211 043 ON, no
    // triggers, the first sensor time 1 744 227 144 732 712 µs (the first packet's
    // time_base) and the sum of the events' µs since it.
    CHECK(c.off == 360223);
    CHECK(c.on == 211043);
    CHECK(c.rising + c.falling == 0);
    CHECK(c.sum_us - c.events * 1744227144732712u == 335555680277u);  // modulo 2^64, exact
    CHECK(source.packetCounts().packets == 100);
    CHECK(source.packetCounts().libcaer_cmp.cd() == c.events);
    CHECK(source.packetCounts().libcaer_cmp.outside_sensor == 0);
  }
}

TEST_CASE("MCAP files written without efio (stored, LZ4 and Zstd chunks) read exactly", "[rosbag2]") {
  // tests/data/mcap/make_small_mcap.py: from the specification, compressed by the lz4 and
  // zstd tools, with the summary that names the topics.
  for (const char* name : {"small-stored.mcap", "small-lz4.mcap", "small-zstd.mcap"}) {
    INFO(name);
    Ros2BagSource source(efio::test::sourcePath(std::string("tests/data/mcap/") + name));
    CHECK(source.storage() == "mcap");
    CHECK(source.info().width == 240);
    CHECK(source.info().height == 180);
    const Batch all = readAll(source);
    REQUIRE(all.imu.size() == 4);
    REQUIRE(all.events.size() == 12);
    for (int k = 0; k < 4; ++k) {
      const efio::Timestamp t = 1'000'000'000 + k * 1'000'000LL;
      CHECK(all.imu[static_cast<std::size_t>(k)].t == t);
      CHECK(all.imu[static_cast<std::size_t>(k)].gyro == Eigen::Vector3d(0.01, 0.02, 0.03));
      CHECK(all.imu[static_cast<std::size_t>(k)].acc == Eigen::Vector3d(0, 0, 9.81));
      const auto at = static_cast<std::size_t>(3 * k);
      CHECK(all.events[at] == efio::Event{t - 3000, 3, 4, true});
      CHECK(all.events[at + 1] == efio::Event{t - 2000, 200, 100, false});
      CHECK(all.events[at + 2] == efio::Event{t - 1000, 239, 179, true});
    }
  }
}

TEST_CASE("ROS 2 event packets: evt3 state across packets, triggers apart, topics by type", "[rosbag2]") {
  const auto dir = efio::test::scratchDir("rosbag2-packets");
  const efio::Timestamp stamp = 5'000'000'000;
  const auto path = dir / "evt3";
  {
    Ros2BagWriter w(path, 640, 480);
    for (const auto& m : {packet(stamp, "evt3", littleEndian({0x8123, 0x6456, 0x0002, 0x2803, 0xA001})),
                          packet(stamp + 10'000'000, "evt3", littleEndian({0x64BA, 0x2004}))})
      w.writeMessage("/event_camera/events", efio::bag::kEventPacketType, m.header.stamp, efio::bag::encode<Wire::cdr>(m));
    efio::bag::ImuMsg imu;
    imu.header.stamp = stamp;
    imu.linear_acceleration = {0, 0, 9.81};
    w.writeMessage("/imu/data", efio::bag::kImuType, stamp, efio::bag::encode<Wire::cdr>(imu));
  }
  Ros2BagSource source(path);
  CHECK(source.topics().events == "/event_camera/events");
  CHECK(source.topics().imu == "/imu/data");
  CHECK(source.info().width == 640);
  const auto batch = source.next();
  REQUIRE(batch);
  CHECK(batch->events == efio::EventArray{{stamp, 3, 2, true}, {stamp + 100'000, 4, 2, false}});
  REQUIRE(batch->imu.size() == 1);
  CHECK(batch->imu[0].acc == Eigen::Vector3d(0, 0, 9.81));
  CHECK(source.triggers() == std::vector<efio::io::ExternalTrigger>{{stamp, true, 0}});
  CHECK(source.packetCounts().packets == 2);
  CHECK_FALSE(source.next());
}

TEST_CASE("an event packet whose times leave the clock's range is an error, not an overflow (found by fuzz_rosmsg)",
          "[rosbag2]") {
  const auto dir = efio::test::scratchDir("rosbag2-range");
  const fs::path path = dir / "mono";
  {
    Ros2BagWriter w(path, 640, 480);
    auto m = packet(5'000'000'000, "mono", std::vector<std::uint8_t>(8, 0));  // one event at time_base
    m.time_base = std::uint64_t{1} << 63;
    w.writeMessage("/events", efio::bag::kEventPacketType, m.header.stamp, efio::bag::encode<Wire::cdr>(m));
  }
  Ros2BagSource source(path);
  CHECK_THROWS_WITH(readAll(source), path.string() + ": topic '/events' message 0: event time 9223372036854775808 ns of "
                                                     "sensor time is out of range on the bag's clock");
}

namespace {

std::string zstd(const std::string& bytes) {
  std::string out(ZSTD_compressBound(bytes.size()), '\0');
  const std::size_t n = ZSTD_compress(out.data(), out.size(), bytes.data(), bytes.size(), 3);
  REQUIRE_FALSE(ZSTD_isError(n));
  out.resize(n);
  return out;
}
// metadata.yaml of `bag` with the compression fields and files given, the rest as written.
void setCompression(const fs::path& bag, const std::string& mode, const std::string& file) {
  std::string meta = slurp(bag / "metadata.yaml");
  const auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = meta.find(from);
    REQUIRE(at != std::string::npos);
    meta.replace(at, from.size(), to);
  };
  replace("compression_format: \"\"", "compression_format: zstd");
  replace("compression_mode: \"\"", "compression_mode: " + mode);
  replace("- " + file.substr(0, file.find(".zstd")), "- " + file);
  writeText(bag / "metadata.yaml", meta);
}

}  // namespace

TEST_CASE("compressed ROS 2 bags (Zstd, FILE and MESSAGE modes, compressed here with libzstd) read as the plain bag",
          "[rosbag2]") {
  const auto dir = efio::test::scratchDir("rosbag2-zstd");
  const Batch all = efio::test::smallSequence();
  const auto write = [&](const fs::path& bag) {
    Ros2BagWriter w(bag, 240, 180);
    efio::test::writeSliced(w, all);
  };
  SECTION("FILE: the whole .db3 in one Zstd file, decompressed to a scratch copy") {
    const fs::path bag = dir / "file";
    write(bag);
    std::ofstream(bag / "file_0.db3.zstd", std::ios::binary) << zstd(slurp(bag / "file_0.db3"));
    fs::remove(bag / "file_0.db3");
    setCompression(bag, "FILE", "file_0.db3.zstd");
    {
      Ros2BagSource source(bag);
      CHECK(source.storage() == "sqlite3");
      efio::test::checkSame(readAll(source), all);
    }
    // Cut: the error names the compressed file.
    const std::string bytes = slurp(bag / "file_0.db3.zstd");
    std::ofstream(bag / "file_0.db3.zstd", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    CHECK_THROWS_WITH(Ros2BagSource(bag), (bag / "file_0.db3.zstd").string() + ": truncated Zstd file (the last frame does not end)");
  }
  SECTION("MESSAGE: each message's bytes a Zstd frame") {
    const fs::path bag = dir / "message";
    write(bag);
    const fs::path db = bag / "message_0.db3";
    {
      sqlite3* handle = nullptr;
      REQUIRE(sqlite3_open(db.string().c_str(), &handle) == SQLITE_OK);
      sqlite3_stmt* read = nullptr;
      sqlite3_stmt* update = nullptr;
      REQUIRE(sqlite3_prepare_v2(handle, "SELECT id, data FROM messages", -1, &read, nullptr) == SQLITE_OK);
      REQUIRE(sqlite3_prepare_v2(handle, "UPDATE messages SET data = ? WHERE id = ?", -1, &update, nullptr) == SQLITE_OK);
      std::vector<std::pair<sqlite3_int64, std::string>> rows;
      while (sqlite3_step(read) == SQLITE_ROW)
        rows.emplace_back(sqlite3_column_int64(read, 0),
                          std::string(static_cast<const char*>(sqlite3_column_blob(read, 1)), static_cast<std::size_t>(sqlite3_column_bytes(read, 1))));
      sqlite3_finalize(read);
      REQUIRE(rows.size() > 100);
      for (const auto& [id, data] : rows) {
        const std::string frame = zstd(data);
        sqlite3_bind_blob(update, 1, frame.data(), static_cast<int>(frame.size()), SQLITE_TRANSIENT);
        sqlite3_bind_int64(update, 2, id);
        REQUIRE(sqlite3_step(update) == SQLITE_DONE);
        sqlite3_reset(update);
      }
      sqlite3_finalize(update);
      sqlite3_close(handle);
    }
    setCompression(bag, "MESSAGE", "message_0.db3");
    {
      Ros2BagSource source(bag);
      efio::test::checkSame(readAll(source), all);
    }
    // A message that is not a Zstd frame: named by topic and index.
    {
      sqlite3* handle = nullptr;
      REQUIRE(sqlite3_open(db.string().c_str(), &handle) == SQLITE_OK);
      REQUIRE(sqlite3_exec(handle,
                           "UPDATE messages SET data = x'00010203' WHERE id = (SELECT m.id FROM messages m JOIN topics t ON "
                           "m.topic_id = t.id WHERE t.name = '/dvs/imu' ORDER BY m.timestamp LIMIT 1 OFFSET 2)",
                           nullptr, nullptr, nullptr) == SQLITE_OK);
      sqlite3_close(handle);
    }
    CHECK_THROWS_WITH(readAll(*std::make_unique<Ros2BagSource>(bag)),
                      db.string() + ": topic '/dvs/imu' message 2: not a Zstd frame (compression_mode MESSAGE)");
  }
}

TEST_CASE("bad ROS 2 bags give a clear error naming the file, field or topic", "[rosbag2]") {
  const auto dir = efio::test::scratchDir("rosbag2-bad");
  const auto writeSmall = [&](const fs::path& path) {
    Ros2BagWriter w(path, 240, 180);
    efio::test::writeSliced(w, efio::test::smallSequence());
  };
  SECTION("metadata.yaml: not YAML, not a bag's, no files, a missing file, compressed") {
    const fs::path bag = dir / "meta";
    writeSmall(bag);
    const std::string meta = (bag / "metadata.yaml").string();
    writeText(meta, "rosbag2_bagfile_information:\n  version: [8\n");
    CHECK_THROWS_WITH(Ros2BagSource(bag), Catch::StartsWith(meta + ":"));
    writeText(meta, "something_else: 1\n");
    CHECK_THROWS_WITH(Ros2BagSource(bag), meta + ": no 'rosbag2_bagfile_information' map: not a ROS 2 bag's metadata");
    writeText(meta, "rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n");
    CHECK_THROWS_WITH(Ros2BagSource(bag), meta + ": 'relative_file_paths' is missing or empty: the bag names no files");
    writeText(meta, "rosbag2_bagfile_information:\n  relative_file_paths: [meta_0.db3, meta_1.db3]\n");
    CHECK_THROWS_WITH(Ros2BagSource(bag), (bag / "meta_1.db3").string() + ": listed in " + meta + " but missing");
    writeText(meta, "rosbag2_bagfile_information:\n  compression_format: lz4\n  compression_mode: FILE\n"
                    "  relative_file_paths: [meta_0.db3]\n");
    CHECK_THROWS_WITH(Ros2BagSource(bag), meta + ": a compressed bag (compression_format 'lz4', compression_mode 'FILE'): "
                                                 "efio reads zstd in FILE or MESSAGE mode");
    writeText(meta, "rosbag2_bagfile_information:\n  storage_identifier: foo\n  relative_file_paths: [meta_0.db3]\n");
    CHECK_THROWS_WITH(Ros2BagSource(bag),
                      (bag / "meta_0.db3").string() + ": ROS 2 bag storage 'foo' is not supported (efio reads sqlite3 and "
                                                    "mcap)");
  }
  SECTION("a file that is not SQLite, or SQLite without a bag's tables") {
    const fs::path bag = dir / "notdb";
    writeSmall(bag);
    const fs::path db = bag / "notdb_0.db3";
    {
      std::fstream f(db, std::ios::binary | std::ios::in | std::ios::out);
      f.seekp(16);
      const std::string garbage(84, 'x');  // the rest of SQLite's file header
      f.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
    }
    CHECK_THROWS_WITH(Ros2BagSource(bag), db.string() + ": cannot read ROS 2 bag (SQLite): not a ROS 2 bag: file is not a database");
    fs::remove(db);
    // An empty SQLite database: SQLite reads it, but there is no topics table.
    {
      std::ofstream(db, std::ios::binary);
    }
    CHECK_THROWS_WITH(Ros2BagSource(bag), db.string() + ": cannot read ROS 2 bag (SQLite): not a ROS 2 bag: no such table: topics");
  }
  SECTION("a topic of the wrong type, a topic asked for that the bag lacks") {
    const fs::path bag = dir / "messages";
    {
      Ros2BagWriter w(bag, 240, 180);
      Batch b;
      b.events = {{1'000'000'000, 1, 1, true}};
      w.write(b);
      efio::bag::ImuMsg imu;
      imu.header.stamp = 1'050'000'000;
      w.writeMessage("/dvs/image_raw", efio::bag::kImuType, imu.header.stamp, efio::bag::encode<Wire::cdr>(imu));
    }
    CHECK_THROWS_WITH(Ros2BagSource(bag), bag.string() + ": topic '/dvs/image_raw' has type sensor_msgs/msg/Imu, expected "
                                                         "sensor_msgs/Image");
    efio::bag::Ros2BagOptions o;
    o.topics.image = "/none";
    CHECK_THROWS_WITH(Ros2BagSource(bag, o), Catch::StartsWith(bag.string() + ": no topic '/none'; topics in the bag: "));
  }
  SECTION("time going backwards (then tolerated), a truncated message") {
    const fs::path bag = dir / "order";
    {
      Ros2BagWriter w(bag, 240, 180);
      Batch b;
      b.events = {{1'000'000'000, 1, 1, true}};
      b.imu = {{1'000'000'000, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
      w.write(b);
      efio::bag::ImuMsg imu;
      imu.header.stamp = 999'000'000;  // stamped earlier, recorded later
      w.writeMessage("/dvs/imu", efio::bag::kImuType, 1'010'000'000, efio::bag::encode<Wire::cdr>(imu));
      auto bytes = efio::bag::encode<Wire::cdr>(imu);
      bytes.erase(bytes.end() - 10, bytes.end());
      w.writeMessage("/dvs/imu", efio::bag::kImuType, 1'020'000'000, bytes);
    }
    {
      Ros2BagSource source(bag);
      CHECK_THROWS_WITH(readAll(source), bag.string() + ": topic '/dvs/imu' message 1: timestamp 0.999000000 s is before the "
                                                        "previous one at 1.000000000 s");
    }
    efio::bag::Ros2BagOptions o;
    o.tolerate_disorder = true;
    {
      Ros2BagSource source(bag, o);
      CHECK_THROWS_WITH(readAll(source), bag.string() + ": topic '/dvs/imu' message 2: message truncated");
    }
  }
  SECTION("images of an unknown encoding, another size, or rows longer than their step (found by fuzz_rosmsg)") {
    const auto fails = [&](const std::string& name, const efio::bag::ImageMsg& image, const std::string& what) {
      const fs::path bag = dir / name;
      {
        Ros2BagWriter w(bag, 3, 2);
        Batch b;
        b.events = {{1'000'000'000, 1, 1, true}};
        w.write(b);
        w.writeMessage("/dvs/image_raw", efio::bag::kImageType, 1'000'000'000, efio::bag::encode<Wire::cdr>(image));
      }
      Ros2BagSource source(bag);
      CHECK_THROWS_WITH(readAll(source), bag.string() + ": topic '/dvs/image_raw' message 0: " + what);
    };
    efio::bag::ImageMsg image;
    image.header.stamp = 1'000'000'000;
    image.width = 3;
    image.height = 2;
    image.encoding = "rgb8";
    image.step = 9;
    image.data.assign(18, 7);
    image.encoding = "yuv422";
    fails("encoding", image, "unsupported image encoding 'yuv422'");
    image.encoding = "rgb8";
    image.width = 2;
    image.step = 6;
    fails("size", image, "image is 2x2, expected 3x2");
    image.width = 3;
    image.step = 3;
    fails("step", image, "image step 3 is less than its width 3 x 3 bytes of rgb8");
  }
  SECTION("MCAP: not MCAP, cut, a record beyond the file, a corrupt or unknown chunk compression") {
    const fs::path bag = dir / "mcap";
    {
      Ros2BagWriter w(bag, 240, 180, {"mcap", "zstd", efio::bag::kEcdTopics, 64 * 1024});
      efio::test::writeSliced(w, efio::test::smallSequence());
    }
    const fs::path file = bag / "mcap_0.mcap";
    const std::string bytes = slurp(file);
    const fs::path bad = dir / "bad.mcap";
    const auto write = [&](const std::string& b) { std::ofstream(bad, std::ios::binary) << b; };
    write("not an mcap file at all");
    CHECK_THROWS_WITH(Ros2BagSource(bad), bad.string() + ": not an MCAP file (no MCAP magic at its start)");
    write(bytes.substr(0, bytes.size() / 2));  // no footer: the topics from a pass over the data
    CHECK_THROWS_WITH(readAll(*std::make_unique<Ros2BagSource>(bad)), Catch::StartsWith(bad.string() + ": byte "));
    // The first record after the magic is the header (op, u64 length): a length past the end.
    std::string beyond = bytes;
    beyond[9 + 7] = '\x7f';
    write(beyond);
    CHECK_THROWS_WITH(Ros2BagSource(bad), Catch::Contains(": byte 8: record of ") && Catch::EndsWith(" bytes beyond the end of the file"));
    // The first chunk: its compression name "zstd" turned into "zstx", then its data spoilt.
    const auto at = bytes.find("zstd");
    REQUIRE(at != std::string::npos);
    std::string unknown = bytes;
    unknown[at + 3] = 'x';
    write(unknown);
    CHECK_THROWS_WITH(readAll(*std::make_unique<Ros2BagSource>(bad)),
                      Catch::Contains("chunk compression 'zstx' is not supported (efio reads lz4, zstd and none)"));
    // Its uncompressed size (u64 before the CRC and the string's length) made 512 MiB: the
    // buffer is allocated without being zeroed (zeroing it timed out under fuzz_rosbag2) and
    // the decompressed size is found wrong.
    std::string huge = bytes;
    for (int k = 0; k < 8; ++k) huge[at - 16 + static_cast<std::size_t>(k)] = k == 3 ? '\x20' : '\0';
    write(huge);
    CHECK_THROWS_WITH(readAll(*std::make_unique<Ros2BagSource>(bad)), Catch::Contains(": Zstd chunk of ") && Catch::EndsWith(" bytes, 536870912 declared"));
    std::string corrupt = bytes;
    for (std::size_t i = at + 4 + 8; i < at + 4 + 8 + 64; ++i) corrupt[i] = '\x55';
    write(corrupt);
    CHECK_THROWS_WITH(readAll(*std::make_unique<Ros2BagSource>(bad)), Catch::Contains(": corrupt Zstd chunk ("));
  }
  SECTION("a topic serialised otherwise than as CDR") {
    const fs::path bag = dir / "json";
    writeSmall(bag);
    const fs::path db = bag / "json_0.db3";
    {
      sqlite3* handle = nullptr;
      REQUIRE(sqlite3_open(db.string().c_str(), &handle) == SQLITE_OK);
      CHECK(sqlite3_exec(handle, "UPDATE topics SET serialization_format = 'json' WHERE name = '/dvs/imu'", nullptr, nullptr,
                         nullptr) == SQLITE_OK);
      sqlite3_close(handle);
    }
    CHECK_THROWS_WITH(Ros2BagSource(bag), db.string() + ": topic '/dvs/imu' is serialised as 'json'; efio reads cdr");
  }
}
