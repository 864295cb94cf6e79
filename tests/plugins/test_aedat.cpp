// The AEDAT plugin: a real DAVIS 346 recording (AEDAT 4.0), files of every version
// written byte by byte here from the format description, and broken files.
#include <catch2/catch.hpp>

#include <lz4frame.h>
#include <zstd.h>

#include <cmath>
#include <fstream>

#include "efio/aedat/fb/events_generated.h"
#include "efio/aedat/fb/frame_generated.h"
#include "efio/aedat/fb/imu_generated.h"
#include "efio/aedat/fb/io_header_generated.h"
#include "efio/core/memory_source.hpp"
#include "efio/plugins/aedat/aedat_source.hpp"
#include "../test_helpers.hpp"

namespace fs = std::filesystem;
using efio::aedat::AedatSource;
namespace fb = efio::aedat::fb;

namespace {

std::string errorOf(const fs::path& path) {
  try {
    AedatSource s(path);
    efio::readAll(s);
  } catch (const efio::Error& e) {
    return e.what();
  }
  return "";
}

void writeBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}
std::string readBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

template <class T>
void put(std::string& out, T v, bool big_endian = false) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian) std::reverse(b, b + sizeof(T));
  out.append(b, sizeof(T));
}

// ---- AEDAT 4.0 ----

std::string streamXml(const std::vector<std::pair<int, std::string>>& streams) {
  std::string x = "<dv version=\"2.0\">\n<node name=\"outInfo\" path=\"/mainloop/Recorder/outInfo/\">\n";
  for (const auto& [id, type] : streams) {
    const std::string n = std::to_string(id);
    x += "<node name=\"" + n + "\" path=\"/mainloop/Recorder/outInfo/" + n + "/\">\n";
    x += "<attr key=\"typeIdentifier\" type=\"string\">" + type + "</attr>\n";
    x += "<node name=\"info\" path=\"/mainloop/Recorder/outInfo/" + n + "/info/\">\n";
    if (type == "EVTS" || type == "FRME")
      x += "<attr key=\"sizeX\" type=\"int\">346</attr>\n<attr key=\"sizeY\" type=\"int\">260</attr>\n";
    x += "</node>\n</node>\n";
  }
  return x + "</node>\n</dv>\n";
}

std::string compress(const flatbuffers::FlatBufferBuilder& b, fb::CompressionType c) {
  const char* data = reinterpret_cast<const char*>(b.GetBufferPointer());
  if (c == fb::CompressionType::NONE) return {data, b.GetSize()};
  std::string out;
  if (c == fb::CompressionType::LZ4) {
    out.resize(LZ4F_compressFrameBound(b.GetSize(), nullptr));
    out.resize(LZ4F_compressFrame(out.data(), out.size(), data, b.GetSize(), nullptr));
  } else {
    out.resize(ZSTD_compressBound(b.GetSize()));
    out.resize(ZSTD_compress(out.data(), out.size(), data, b.GetSize(), 3));
  }
  return out;
}

struct Aedat4Writer {
  std::string bytes = "#!AER-DAT4.0\r\n";
  fb::CompressionType compression;

  Aedat4Writer(fb::CompressionType c, const std::vector<std::pair<int, std::string>>& streams, int compression_id = -1)
      : compression(c) {
    flatbuffers::FlatBufferBuilder b;
    const auto xml = b.CreateString(streamXml(streams));
    fb::FinishSizePrefixedIOHeaderBuffer(
        b, fb::CreateIOHeader(b, compression_id >= 0 ? static_cast<fb::CompressionType>(compression_id) : c, -1, xml));
    bytes.append(reinterpret_cast<const char*>(b.GetBufferPointer()), b.GetSize());
  }
  void packet(int stream, const flatbuffers::FlatBufferBuilder& b) {
    const std::string data = compress(b, compression);
    put<std::int32_t>(bytes, stream);
    put<std::int32_t>(bytes, static_cast<std::int32_t>(data.size()));
    bytes += data;
  }
  void events(int stream, const std::vector<fb::Event>& e) {
    flatbuffers::FlatBufferBuilder b;
    fb::FinishSizePrefixedEventPacketBuffer(b, fb::CreateEventPacketDirect(b, &e));
    packet(stream, b);
  }
  void imu(int stream, std::int64_t t, float ax, float gz) {
    flatbuffers::FlatBufferBuilder b;
    std::vector<flatbuffers::Offset<fb::Imu>> samples = {fb::CreateImu(b, t, 25.0f, ax, 0.0f, -1.0f, 0.0f, 0.0f, gz)};
    fb::FinishSizePrefixedImuPacketBuffer(b, fb::CreateImuPacketDirect(b, &samples));
    packet(stream, b);
  }
  void frame(int stream, std::int64_t t, const std::vector<std::uint8_t>& pixels, std::int64_t exposure) {
    flatbuffers::FlatBufferBuilder b;
    fb::FinishSizePrefixedFrameBuffer(b, fb::CreateFrameDirect(b, t, t - exposure / 2, t + exposure / 2, t - exposure / 2,
                                                                t + exposure / 2, fb::FrameFormat::GRAY, 346, 260, 0, 0,
                                                                &pixels, exposure, fb::FrameSource::SENSOR));
    packet(stream, b);
  }
};

// A small file of every stream, the same whatever the compression.
Aedat4Writer smallAedat4(fb::CompressionType c) {
  Aedat4Writer w(c, {{0, "EVTS"}, {1, "FRME"}, {2, "IMUS"}});
  std::vector<fb::Event> e;
  for (int i = 0; i < 1000; ++i)
    e.emplace_back(1'000'000 + i * 3, static_cast<std::int16_t>(i % 346), static_cast<std::int16_t>((i * 7) % 260), i % 2 == 0);
  w.events(0, e);
  w.imu(2, 1'000'500, 0.5f, 90.0f);
  std::vector<std::uint8_t> pixels(346 * 260);
  for (std::size_t k = 0; k < pixels.size(); ++k) pixels[k] = static_cast<std::uint8_t>(k * 31);
  w.frame(1, 1'002'000, pixels, 4000);
  return w;
}

}  // namespace

TEST_CASE("the real DAVIS 346 AEDAT 4.0 recording reads completely", "[aedat][real-data]") {
  AedatSource s(efio::test::sourcePath("tests/data/aedat4-davis346/davis.aedat4"));
  CHECK(s.version() == efio::aedat::Version::Aedat4);
  CHECK(s.info().width == 346);
  CHECK(s.info().height == 260);
  CHECK(s.info().has_events);
  CHECK(s.info().has_frames);
  CHECK(s.info().has_imu);
  std::size_t events = 0, batches = 0;
  std::vector<efio::ImuSample> imu;
  std::vector<efio::Frame> frames;
  efio::Timestamp last_event = 0;
  while (auto b = s.next()) {
    ++batches;
    for (const auto& e : b->events) {
      REQUIRE(e.t >= last_event);
      REQUIRE(e.x < 346);
      REQUIRE(e.y < 260);
      last_event = e.t;
    }
    events += b->events.size();
    imu.insert(imu.end(), b->imu.begin(), b->imu.end());
    for (auto& f : b->frames) frames.push_back(f);
  }
  CHECK(events == 117'667);
  CHECK(imu.size() == 130);
  REQUIRE(frames.size() == 3);
  for (const auto& f : frames) {
    CHECK(f.image.cols == 346);
    CHECK(f.image.rows == 260);
    CHECK(f.image.type() == CV_8UC1);
    CHECK(f.exposure.has_value());
  }
  CHECK(*frames[0].exposure == efio::microseconds(4773));  // end minus start of exposure
  CHECK(batches > 1);  // streamed, not read whole
  double mean_acc = 0;
  for (std::size_t k = 0; k < imu.size(); ++k) {
    if (k > 0) CHECK(imu[k].t > imu[k - 1].t);
    mean_acc += imu[k].acc.norm() / static_cast<double>(imu.size());
  }
  INFO("mean |acc| " << mean_acc << " m/s^2");
  CHECK(mean_acc == Approx(9.81).margin(0.5));  // at rest: gravity, in m/s² (the file has g)
  CHECK(s.counts().triggers > 0);
}

TEST_CASE("AEDAT 4.0 files written here read back exactly with every compression", "[aedat]") {
  const fs::path dir = efio::test::scratchDir("aedat4_roundtrip");
  for (const auto c : {fb::CompressionType::NONE, fb::CompressionType::LZ4, fb::CompressionType::ZSTD}) {
    std::string name = "c";  // appended, not "c" + ...: GCC 12 warns (-Wrestrict) on inserting in front
    name += std::to_string(static_cast<int>(c)) + ".aedat4";
    const fs::path file = dir / name;
    writeBytes(file, smallAedat4(c).bytes);
    AedatSource s(file);
    const efio::Batch all = efio::readAll(s);
    INFO("compression " << static_cast<int>(c));
    REQUIRE(all.events.size() == 1000);
    CHECK(all.events[7].t == (1'000'000 + 21) * 1000LL);  // µs to ns
    CHECK(all.events[7].x == 7);
    CHECK(all.events[7].y == 49);
    CHECK_FALSE(all.events[7].polarity);
    REQUIRE(all.imu.size() == 1);
    CHECK(all.imu[0].acc.x() == Approx(0.5 * 9.81));
    CHECK(all.imu[0].acc.z() == Approx(-9.81));
    CHECK(all.imu[0].gyro.z() == Approx(M_PI / 2));
    REQUIRE(all.frames.size() == 1);
    CHECK(all.frames[0].t == 1'002'000'000LL);
    CHECK(*all.frames[0].exposure == 4'000'000LL);
    CHECK(all.frames[0].image.at<std::uint8_t>(1, 2) == static_cast<std::uint8_t>((346 + 2) * 31));
  }
}

TEST_CASE("broken AEDAT 4.0 files give clear errors", "[aedat]") {
  const fs::path dir = efio::test::scratchDir("aedat4_broken");
  const std::string good = smallAedat4(fb::CompressionType::LZ4).bytes;

  const std::string real = readBytes(efio::test::sourcePath("tests/data/aedat4-davis346/davis.aedat4"));
  writeBytes(dir / "cut.aedat4", real.substr(0, real.size() / 2));
  CHECK_THAT(errorOf(dir / "cut.aedat4"), Catch::Contains("cut.aedat4: byte ") && Catch::Contains("(truncated file?)"));

  writeBytes(dir / "header_cut.aedat4", good.substr(0, 30));
  CHECK_THAT(errorOf(dir / "header_cut.aedat4"), Catch::Contains("beyond the end of the file"));

  writeBytes(dir / "compression.aedat4", Aedat4Writer(fb::CompressionType::LZ4, {{0, "EVTS"}}, 7).bytes);
  CHECK_THAT(errorOf(dir / "compression.aedat4"),
             Catch::EndsWith("compression.aedat4: byte 14: unknown compression id 7 (0 none, 1 LZ4, 2 LZ4 high, 3 Zstd, 4 Zstd high)"));

  Aedat4Writer missing(fb::CompressionType::LZ4, {{0, "EVTS"}, {2, "IMUS"}});
  missing.imu(5, 1000, 0, 0);
  writeBytes(dir / "stream.aedat4", missing.bytes);
  CHECK_THAT(errorOf(dir / "stream.aedat4"),
             Catch::EndsWith("packet of stream id 5, which is not in the header's stream table (ids 0, 2)"));

  // The first packet's LZ4 data overwritten in its middle.
  Aedat4Writer corrupt(fb::CompressionType::LZ4, {{0, "EVTS"}});
  const std::size_t header_end = corrupt.bytes.size();
  std::vector<fb::Event> e(500, fb::Event(1, 2, 3, true));
  for (int i = 0; i < 500; ++i) e[static_cast<std::size_t>(i)] = fb::Event(i * 11, static_cast<std::int16_t>(i % 300), 3, i % 3 == 0);
  corrupt.events(0, e);
  for (std::size_t k = header_end + 8 + 20; k < header_end + 8 + 60; ++k) corrupt.bytes[k] = static_cast<char>(0xFF);
  writeBytes(dir / "lz4.aedat4", corrupt.bytes);
  CHECK_THAT(errorOf(dir / "lz4.aedat4"), Catch::Contains("packet of stream 0: ") &&
                                              (Catch::Contains("corrupt LZ4 data") || Catch::Contains("LZ4 frame ends early")));

  Aedat4Writer garbage(fb::CompressionType::NONE, {{0, "EVTS"}});
  put<std::int32_t>(garbage.bytes, 0);
  put<std::int32_t>(garbage.bytes, 16);
  garbage.bytes += std::string(16, '\x7f');
  writeBytes(dir / "garbage.aedat4", garbage.bytes);
  CHECK_THAT(errorOf(dir / "garbage.aedat4"), Catch::EndsWith("packet of stream 0 is not a valid EVTS FlatBuffer"));

  Aedat4Writer back(fb::CompressionType::ZSTD, {{2, "IMUS"}});
  back.imu(2, 1000, 0, 0);
  back.imu(2, 900, 0, 0);
  writeBytes(dir / "back.aedat4", back.bytes);
  CHECK_THAT(errorOf(dir / "back.aedat4"), Catch::EndsWith("back.aedat4: IMU timestamp 900000 ns goes back in time (previous 1000000 ns)"));
  {
    AedatSource tolerant(dir / "back.aedat4", {.tolerate_disorder = true});
    CHECK(efio::readAll(tolerant).imu.size() == 1);
    CHECK(tolerant.dropped().imu == 1);
  }

  // Found by fuzz_aedat: µs beyond what 64-bit ns hold overflowed.
  Aedat4Writer far(fb::CompressionType::LZ4, {{0, "EVTS"}});
  far.events(0, {fb::Event(418'292'144'893'025'123, 1, 2, true)});
  writeBytes(dir / "far.aedat4", far.bytes);
  CHECK_THAT(errorOf(dir / "far.aedat4"), Catch::EndsWith("timestamp 418292144893025123 µs out of range"));

  writeBytes(dir / "none.aedat4", "#!AER-DAT9.9\r\nxyz");
  CHECK_THAT(errorOf(dir / "none.aedat4"), Catch::EndsWith("not an AEDAT file (the first line is none of #!AER-DAT2.0, 3.1 or 4.0)"));
}

// ---- AEDAT 2.0 ----

TEST_CASE("an AEDAT 2.0 file of DAVIS words reads back exactly", "[aedat]") {
  std::string f = "#!AER-DAT2.0\r\n# This is a raw AE data file created by a hand\r\n# HardwareInterface: DAVIS240C\r\n"
                  "# ImuAccelScale: 4096\r\n# ImuGyroScale: 32.8\r\n";
  const auto word = [&f](std::uint32_t address, std::int32_t ts) {
    put<std::uint32_t>(f, address, true);
    put<std::int32_t>(f, ts, true);
  };
  const auto polarity = [](std::uint32_t x, std::uint32_t y, bool on) { return (y << 22) | (x << 12) | (on ? 0x800u : 0u); };
  word(polarity(10, 20, true), 100);
  word(polarity(239, 0, false), 101);
  word(0x400u, 102);  // special: an external trigger
  // One IMU sample: acc (4096, -4096, 2048) = (1, -1, 0.5) g, temperature, gyro (32.8, 0, -65.6) = (1, 0, -2) °/s.
  const std::int16_t raw[7] = {4096, -4096, 2048, 300, 328 / 10, 0, -656 / 10};
  for (std::uint32_t type = 0; type < 7; ++type)
    word(0x80000800u | (type << 28) | ((static_cast<std::uint32_t>(static_cast<std::uint16_t>(raw[type])) & 0xFFFFu) << 12), 200);
  word(0x80000000u | (5u << 12), 300);  // an APS readout word: skipped
  word(polarity(3, 179, true), -2'147'483'000);  // after the 32-bit wrap
  const fs::path file = efio::test::scratchDir("aedat2") / "hand.aedat";
  writeBytes(file, f);

  AedatSource s(file);
  CHECK(s.version() == efio::aedat::Version::Aedat2);
  CHECK(s.info().width == 240);
  CHECK(s.info().height == 180);
  CHECK(s.info().has_imu);
  const efio::Batch all = efio::readAll(s);
  REQUIRE(all.events.size() == 3);
  CHECK(all.events[0] == efio::Event{100'000, 10, 179 - 20, true});  // jAER's y is up
  CHECK(all.events[1] == efio::Event{101'000, 239, 179, false});
  CHECK(all.events[2] == efio::Event{((std::int64_t{1} << 32) - 2'147'483'000) * 1000, 3, 0, true});
  REQUIRE(all.imu.size() == 1);
  CHECK(all.imu[0].t == 200'000);
  CHECK(all.imu[0].acc.x() == Approx(9.81));
  CHECK(all.imu[0].acc.y() == Approx(-9.81));
  CHECK(all.imu[0].acc.z() == Approx(0.5 * 9.81));
  CHECK(all.imu[0].gyro.x() == Approx(32.0 / 32.8 * M_PI / 180));
  CHECK(all.imu[0].gyro.z() == Approx(-65.0 / 32.8 * M_PI / 180));
  CHECK(s.counts().triggers == 1);

  writeBytes(file.parent_path() / "cut.aedat", f.substr(0, f.size() - 3));
  CHECK_THAT(errorOf(file.parent_path() / "cut.aedat"),
             Catch::Contains("cut.aedat: byte ") && Catch::EndsWith("truncated record (the data is not a whole number of 8-byte records)"));
}

namespace {

// An AEDAT 2.0 file of a DAVIS 240C with `header` lines and one IMU sample: raw acc
// (0, 0, 4096), gyro (0, 0, 328).
fs::path aedat2WithImu(const std::string& name, const std::string& header) {
  std::string f = "#!AER-DAT2.0\r\n# HardwareInterface: DAVIS240C\r\n" + header;
  const std::int16_t raw[7] = {0, 0, 4096, 300, 0, 0, 328};
  for (std::uint32_t type = 0; type < 7; ++type) {
    put<std::uint32_t>(f, 0x80000800u | (type << 28) | (static_cast<std::uint32_t>(static_cast<std::uint16_t>(raw[type])) << 12), true);
    put<std::int32_t>(f, 200, true);
  }
  static const fs::path dir = efio::test::scratchDir("aedat2-imu-scale");  // once: it starts empty
  const fs::path file = dir / name;
  writeBytes(file, f);
  return file;
}

}  // namespace

TEST_CASE("an AEDAT 2.0 file's IMU full scale comes from jAER's header, or from the user", "[aedat]") {
  // As jAER writes its preferences (±8 g: 4096 LSB/g; ±1000 °/s: 32.768 LSB per °/s) ...
  const fs::path prefs = aedat2WithImu("prefs.aedat",
                                       "# <entry key=\"ImuAccelScale\" value=\"ImuAccelScaleG8\"/>\r\n"
                                       "# <entry key=\"DAVIS240C.IMU.GyroScale\" value=\"GyroFullScaleDegPerSec1000\"/>\r\n");
  // ... and as the MPU's registers (full scale select 2 in bits 3-4: ±8 g, ±1000 °/s).
  const fs::path registers = aedat2WithImu("registers.aedat",
                                           "# <entry key=\"DAVIS240C.CPLDByte.imu4_ACCEL_CONFIG\" value=\"16\"/>\r\n"
                                           "# <entry key=\"DAVIS240C.CPLDByte.imu3_GYRO_CONFIG\" value=\"16\"/>\r\n");
  const fs::path none = aedat2WithImu("none.aedat", "# created by a hand\r\n");
  efio::aedat::AedatOptions given;
  given.imu_acc_range_g = 8;
  given.imu_gyro_range_dps = 1000;
  for (const auto& [file, options] : {std::pair{prefs, efio::aedat::AedatOptions{}}, {registers, {}}, {none, given}}) {
    INFO(file);
    AedatSource s(file, options);
    const efio::Batch all = efio::readAll(s);
    REQUIRE(all.imu.size() == 1);
    CHECK(all.imu[0].acc.z() == Approx(9.81));  // gravity, not the 4.9 m/s² of a ±4 g fallback
    CHECK(all.imu[0].gyro.z() == Approx(328 / 32.768 * M_PI / 180));
  }
  CHECK(errorOf(none) == none.string() +
                             ": the header does not say the IMU's accelerometer and gyroscope full scale (no ImuAccelScale / "
                             "ImuGyroScale entry or imu4_ACCEL_CONFIG / imu3_GYRO_CONFIG register); give it with --imu-range G,DPS "
                             "(e.g. 8,1000 for ±8 g, ±1000 °/s)");
  const fs::path accel_only = aedat2WithImu("accel-only.aedat", "# <entry key=\"ImuAccelScale\" value=\"ImuAccelScaleG16\"/>\r\n");
  CHECK_THAT(errorOf(accel_only), Catch::Contains("does not say the IMU's gyroscope full scale"));
}

// ---- AEDAT 3.1 ----

namespace {

std::string packetHeader(std::int16_t type, std::int32_t event_size, std::int32_t overflow, std::int32_t number) {
  std::string h;
  put<std::int16_t>(h, type);
  put<std::int16_t>(h, 1);  // source
  put<std::int32_t>(h, event_size);
  put<std::int32_t>(h, 4);  // offset of the timestamp in an event
  put<std::int32_t>(h, overflow);
  put<std::int32_t>(h, number);  // capacity
  put<std::int32_t>(h, number);
  put<std::int32_t>(h, number);  // valid
  return h;
}

}  // namespace

TEST_CASE("an AEDAT 3.1 file of polarity, IMU6 and frame packets reads back exactly", "[aedat]") {
  std::string f = "#!AER-DAT3.1\r\n#Format: RAW\r\n#Source 1: DAVIS240C\r\n#!END-HEADER\r\n";
  f += packetHeader(1, 8, 1, 3);  // overflow 1: times + 2^31 µs
  const auto polarity = [&f](std::uint32_t x, std::uint32_t y, bool on, std::int32_t ts, bool valid = true) {
    put<std::uint32_t>(f, (x << 17) | (y << 2) | (on ? 2u : 0u) | (valid ? 1u : 0u));
    put<std::int32_t>(f, ts);
  };
  polarity(5, 6, true, 10);
  polarity(7, 8, false, 11, false);  // invalidated: dropped
  polarity(239, 179, false, 12);
  f += packetHeader(3, 36, 1, 1);
  put<std::uint32_t>(f, 1);
  put<std::int32_t>(f, 20);
  for (const float v : {0.0f, 0.0f, -1.0f, 180.0f, 0.0f, 0.0f, 30.0f}) put<float>(f, v);
  f += packetHeader(2, 36 + 2 * 4 * 3, 1, 1);  // a 4x3 gray frame
  put<std::uint32_t>(f, 1u | (1u << 1));
  for (const std::int32_t v : {30, 40, 32, 36, 4, 3, 0, 0}) put<std::int32_t>(f, v);
  for (int k = 0; k < 12; ++k) put<std::uint16_t>(f, static_cast<std::uint16_t>(k * 256 * 20));
  const fs::path file = efio::test::scratchDir("aedat31") / "hand.aedat";
  writeBytes(file, f);

  AedatSource s(file);
  CHECK(s.version() == efio::aedat::Version::Aedat31);
  CHECK(s.info().width == 240);
  CHECK(s.info().has_events);
  CHECK(s.info().has_imu);
  CHECK(s.info().has_frames);
  const efio::Batch all = efio::readAll(s);
  const std::int64_t base = std::int64_t{1} << 31;
  REQUIRE(all.events.size() == 2);
  CHECK(all.events[0] == efio::Event{(base + 10) * 1000, 5, 6, true});
  CHECK(all.events[1] == efio::Event{(base + 12) * 1000, 239, 179, false});
  REQUIRE(all.imu.size() == 1);
  CHECK(all.imu[0].t == (base + 20) * 1000);
  CHECK(all.imu[0].acc.z() == Approx(-9.81));
  CHECK(all.imu[0].gyro.x() == Approx(M_PI));
  REQUIRE(all.frames.size() == 1);
  CHECK(all.frames[0].t == (base + 34) * 1000);  // the exposure's middle
  CHECK(*all.frames[0].exposure == 4'000);
  CHECK(all.frames[0].image.cols == 4);
  CHECK(all.frames[0].image.rows == 3);
  CHECK(all.frames[0].image.at<std::uint8_t>(2, 3) == 11 * 20);  // 16 bit to 8 bit

  writeBytes(file.parent_path() / "cut.aedat", f.substr(0, f.size() - 5));
  CHECK_THAT(errorOf(file.parent_path() / "cut.aedat"),
             Catch::Contains("truncated packet of type 2: 60 bytes declared, 55 left"));
  // Found by fuzz_aedat: events shorter than their info word were read past the packet.
  std::string tiny = "#!AER-DAT3.1\r\n#!END-HEADER\r\n" + packetHeader(1, 2, 0, 1) + "ab";
  writeBytes(file.parent_path() / "tiny.aedat", tiny);
  CHECK_THAT(errorOf(file.parent_path() / "tiny.aedat"),
             Catch::EndsWith("corrupt packet header (type 1, event size 2, capacity 1, number 1, overflow 0)"));
  writeBytes(file.parent_path() / "header.aedat", "#!AER-DAT3.1\r\n#Format: RAW\r\n");
  CHECK_THAT(errorOf(file.parent_path() / "header.aedat"), Catch::EndsWith("truncated header (no #!END-HEADER line)"));
}
