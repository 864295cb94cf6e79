// AEDAT 3.1 (libcaer): ASCII header "#!AER-DAT3.1\r\n" ... "#!END-HEADER\r\n", then
// packets: a 28-byte little-endian header {int16 type, int16 source, int32 eventSize,
// int32 tsOffset, int32 tsOverflow, int32 capacity, int32 number, int32 valid} and
// capacity × eventSize bytes of events. Times are (tsOverflow << 31) | ts, in µs.
//   type 1 polarity (8 bytes): u32 data (bit 0 valid, bit 1 polarity, y bits 2-16,
//          x bits 17-31), int32 ts
//   type 2 frame: u32 info (bit 0 valid, channels bits 1-3), int32 ts start/end of frame,
//          start/end of exposure, int32 lengthX, lengthY, positionX, positionY, then
//          u16 pixels (row-major from the top-left, 16-bit range)
//   type 3 IMU6 (36 bytes): u32 info, int32 ts, float accel xyz (g), gyro xyz (°/s), temp
//   type 4 IMU9 (48 bytes): IMU6 and a magnetometer
//   type 0 special: counted as triggers; other types skipped.
#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "reader.hpp"

namespace efio::aedat::detail {
namespace {

constexpr std::size_t kPacketHeader = 28;
constexpr std::uint64_t kMaxPacketBytes = std::uint64_t{256} << 20;

class Aedat31Reader final : public Reader {
 public:
  Aedat31Reader(const std::filesystem::path& path, const AedatOptions& o) : file_(path), options_(o) {
    std::string header;
    for (bool first = true;; first = false) {
      if (file_.atEnd()) file_.fail(file_.offset(), "truncated header (no #!END-HEADER line)");
      const std::string line = file_.line();
      if (first && line.rfind("#!AER-DAT3.1", 0) != 0) file_.fail(0, "not an AEDAT 3.1 file");
      if (line.rfind("#!END-HEADER", 0) == 0) break;
      if (line.empty() || line[0] != '#') file_.fail(file_.offset(), "header line without '#' before #!END-HEADER");
      header += line + "\n";
    }
    auto [w, h] = sensorSizeFromName(header);
    if (o.width > 0) {
      w = o.width;
      h = o.height;
    }
    info.name = file_.name();
    info.width = w;
    info.height = h;
    scanTypes();
  }

  bool next(Batch& out) override {
    if (file_.atEnd()) return false;
    const std::uint64_t at = file_.offset();
    const PacketHeader header = packetHeader();
    // Plain copies: lambdas below capture them (clang 14 cannot capture structured bindings).
    const std::int16_t type = header.type;
    const std::int32_t size = header.size, overflow = header.overflow, capacity = header.capacity, number = header.number;
    const std::uint64_t bytes = header.bytes;
    // Every event holds at least its info word and its timestamp.
    if (size < 8 || capacity < 0 || number < 0 || number > capacity || overflow < 0 || bytes > kMaxPacketBytes)
      file_.fail(at, "corrupt packet header (type " + std::to_string(type) + ", event size " + std::to_string(size) +
                         ", capacity " + std::to_string(capacity) + ", number " + std::to_string(number) +
                         ", overflow " + std::to_string(overflow) + ")");
    if (bytes > file_.remaining())
      file_.fail(at, "truncated packet of type " + std::to_string(type) + ": " + std::to_string(bytes) + " bytes declared, " +
                         std::to_string(file_.remaining()) + " left");
    const auto data = file_.bytes(static_cast<std::size_t>(bytes), "a packet");
    ++counts.packets;
    const std::int64_t high = std::int64_t{overflow} << 31;
    const auto time = [&](const std::uint8_t* p) { return file_.nanoseconds(high | (littleEndian<std::int32_t>(p) & 0x7FFFFFFF), at); };
    const auto need = [&](int minimum) {
      if (size < minimum) file_.fail(at, "packet of type " + std::to_string(type) + " with " + std::to_string(size) + "-byte events");
    };
    for (std::int32_t k = 0; k < number; ++k) {
      const std::uint8_t* e = &data[static_cast<std::size_t>(k) * static_cast<std::size_t>(size)];
      const std::uint32_t word = littleEndian<std::uint32_t>(e);
      if (!(word & 1u)) continue;  // invalidated by the device
      switch (type) {
        case 0:
          ++counts.triggers;
          break;
        case 1: {
          need(8);
          if (!options_.read_events) break;
          const int y = static_cast<int>((word >> 2) & 0x7FFFu), x = static_cast<int>(word >> 17);
          if (info.width > 0 && (x >= info.width || y >= info.height))
            file_.fail(at, "event at (" + std::to_string(x) + ", " + std::to_string(y) + ") outside the " +
                               std::to_string(info.width) + "x" + std::to_string(info.height) + " sensor");
          out.events.push_back({time(e + 4), static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), (word & 2u) != 0});
          break;
        }
        case 2:
          need(36);
          if (options_.read_frames) out.frames.push_back(frame(e, static_cast<std::size_t>(size), time, at));
          break;
        case 3:
        case 4: {
          need(type == 3 ? 36 : 48);
          float v[6];
          std::memcpy(v, e + 8, sizeof v);
          ImuSample s;
          s.t = time(e + 4);
          s.acc = kGravity * Eigen::Vector3d(v[0], v[1], v[2]);
          s.gyro = kDegToRad * Eigen::Vector3d(v[3], v[4], v[5]);
          if (!s.acc.allFinite() || !s.gyro.allFinite()) file_.fail(at, "IMU sample that is not finite");
          out.imu.push_back(s);
          break;
        }
        default:
          ++counts.skipped_packets;
          k = number;  // the whole packet
      }
    }
    return true;
  }

 private:
  template <class Time>
  Frame frame(const std::uint8_t* e, std::size_t size, const Time& time, std::uint64_t at) {
    const std::uint32_t word = littleEndian<std::uint32_t>(e);
    const int channels = static_cast<int>((word >> 1) & 0x7u);
    const auto lx = littleEndian<std::int32_t>(e + 20), ly = littleEndian<std::int32_t>(e + 24);
    const std::uint64_t pixels = static_cast<std::uint64_t>(std::max(0, lx)) * static_cast<std::uint64_t>(std::max(0, ly)) *
                                 static_cast<std::uint64_t>(channels);
    if ((channels != 1 && channels != 3 && channels != 4) || lx <= 0 || ly <= 0 || 36 + 2 * pixels > size)
      file_.fail(at, "frame of " + std::to_string(lx) + "x" + std::to_string(ly) + "x" + std::to_string(channels) +
                         " pixels in a " + std::to_string(size) + "-byte event");
    cv::Mat wide(ly, lx, CV_16UC(channels));
    std::memcpy(wide.data, e + 36, 2 * pixels);
    cv::Mat narrow;
    wide.convertTo(narrow, CV_8U, 1.0 / 256.0);
    Frame f;
    const Timestamp start = time(e + 12), end = time(e + 16);
    f.t = start + (end - start) / 2;
    if (end > start) f.exposure = end - start;
    if (channels == 1) f.image = narrow;
    else cv::cvtColor(narrow, f.image, channels == 3 ? cv::COLOR_RGB2GRAY : cv::COLOR_RGBA2GRAY);
    if (info.width == 0) {
      info.width = lx;
      info.height = ly;
    }
    return f;
  }

  struct PacketHeader {
    std::int16_t type;
    std::int32_t size, overflow, capacity, number;
    std::uint64_t bytes;  // of events that follow: size × capacity
  };
  PacketHeader packetHeader() {
    std::uint8_t h[kPacketHeader];
    file_.read(h, kPacketHeader, "a packet header");
    PacketHeader p{littleEndian<std::int16_t>(h), littleEndian<std::int32_t>(h + 4), littleEndian<std::int32_t>(h + 12),
                   littleEndian<std::int32_t>(h + 16), littleEndian<std::int32_t>(h + 20), 0};
    p.bytes = static_cast<std::uint64_t>(std::max(0, p.size)) * static_cast<std::uint64_t>(std::max(0, p.capacity));
    return p;
  }

  // Which streams the file holds, from its packet headers (the data is skipped).
  void scanTypes() {
    const std::uint64_t start = file_.offset();
    while (file_.remaining() >= kPacketHeader) {
      const std::uint64_t at = file_.offset();
      const PacketHeader h = packetHeader();
      const auto type = h.type;
      if (type == 1) info.has_events = true;
      if (type == 2) info.has_frames = true;
      if (type == 3 || type == 4) info.has_imu = true;
      if (h.bytes > file_.remaining()) break;  // next() reports it where it is
      file_.seek(at + kPacketHeader + h.bytes);
    }
    file_.seek(start);
  }

  File file_;
  AedatOptions options_;
};

}  // namespace

std::unique_ptr<Reader> openAedat31(const std::filesystem::path& path, const AedatOptions& o) {
  return std::make_unique<Aedat31Reader>(path, o);
}

}  // namespace efio::aedat::detail
