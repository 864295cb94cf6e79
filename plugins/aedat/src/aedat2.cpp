// AEDAT 2.0 (jAER): '#' header lines from "#!AER-DAT2.0", then big-endian records
// {int32 address, int32 timestamp µs}. DAVIS addresses:
//   bit 31 clear, bit 10 set:  special (external trigger): counted
//   bit 31 clear:              polarity; y bits 22-30, x bits 12-21, polarity bit 11
//   bit 31 and bit 11 set:     IMU; type bits 28-30 (0-2 accel xyz, 3 temperature,
//                              4-6 gyro xyz), value int16 in bits 12-27; 7 words a sample
//   bit 31 set otherwise:      APS readout: skipped (efio reads frames from 3.1 and 4.0)
// jAER puts y = 0 at the bottom row; efio's images have it at the top, so y is flipped.
// The IMU's full scale is in the header, as jAER's preferences (imuScale below).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <regex>

#include "reader.hpp"

namespace efio::aedat::detail {
namespace {

constexpr std::size_t kRecordsPerRead = 8192;

// An MPU-6x50's int16 spans ±R at full scale R: 32768/R LSB per unit, 16384 LSB/g at
// ±2 g, 131 LSB/(°/s) at ±250 °/s (the datasheet rounds them; jAER's table has 63.5 for
// ±500 °/s where the datasheet says 65.5).
double lsbPer(double full_scale) { return 32768.0 / full_scale; }

// The full scale from jAER's header, which holds its preferences as XML entries:
//   <entry key="ImuAccelScale" value="ImuAccelScaleG8"/>              (also "…IMU.AccelScale")
//   <entry key="ImuGyroScale" value="GyroFullScaleDegPerSec1000"/>    (also "…IMU.GyroScale")
// or the MPU's configuration registers, full scale select in bits 3-4 (0-3: ±2/4/8/16 g,
// ±250/500/1000/2000 °/s): <entry key="CPLDByte.imu4_ACCEL_CONFIG" value="16"/>. A number
// after the key ("# ImuAccelScale: 4096") is the sensitivity in LSB per g or per °/s.
std::optional<double> imuScale(const std::string& header, bool accel) {
  static const std::regex acc_name("ImuAccelScaleG(2|4|8|16)\\b"), gyro_name("GyroFullScaleDegPerSec(250|500|1000|2000)\\b");
  static const std::regex acc_number("ImuAccelScale[ \\t]*[:=]?[ \\t]*([0-9]+(\\.[0-9]+)?)"),
      gyro_number("ImuGyroScale[ \\t]*[:=]?[ \\t]*([0-9]+(\\.[0-9]+)?)");
  static const std::regex acc_register("imu4_ACCEL_CONFIG[^0-9\\n]*([0-9]+)"), gyro_register("imu3_GYRO_CONFIG[^0-9\\n]*([0-9]+)");
  std::smatch m;
  // strtod/strtoll, not stod: a header of 400 digits must not throw out_of_range
  const auto number = [&m] { return std::strtod(m[1].str().c_str(), nullptr); };
  if (std::regex_search(header, m, accel ? acc_name : gyro_name)) return lsbPer(number());
  if (std::regex_search(header, m, accel ? acc_number : gyro_number))
    if (const double v = number(); v > 0 && std::isfinite(v)) return v;
  if (std::regex_search(header, m, accel ? acc_register : gyro_register)) {
    const long long select = (std::strtoll(m[1].str().c_str(), nullptr, 10) >> 3) & 3;
    return lsbPer((accel ? 2.0 : 250.0) * static_cast<double>(1 << select));
  }
  return std::nullopt;
}

class Aedat2Reader final : public Reader {
 public:
  Aedat2Reader(const std::filesystem::path& path, const AedatOptions& o) : file_(path), options_(o) {
    std::string header;
    // Header lines start with '#'; the first byte that does not ends the header.
    while (!file_.atEnd()) {
      const std::uint64_t at = file_.offset();
      char c = 0;
      file_.read(&c, 1, "the header");
      file_.seek(at);
      if (c != '#') break;
      const std::string line = file_.line();
      if (header.empty() && line.rfind("#!AER-DAT2.0", 0) != 0) file_.fail(0, "not an AEDAT 2.0 file");
      header += line + "\n";
    }
    data_start_ = file_.offset();
    auto [w, h] = sensorSizeFromName(header);
    if (o.width > 0) {
      w = o.width;
      h = o.height;
    }
    if (w == 0) {  // jAER names the chip in its header; without it, the DAVIS 240C
      w = 240;
      h = 180;
    }
    info.name = file_.name();
    info.width = w;
    info.height = h;
    info.has_events = true;
    info.has_imu = true;  // DAVIS files carry IMU words when the IMU was on; checked below
    if ((file_.size() - data_start_) % 8 != 0)
      file_.fail(file_.size() - (file_.size() - data_start_) % 8, "truncated record (the data is not a whole number of 8-byte records)");
    info.has_imu = scanForImu();
    if (info.has_imu) {
      const auto acc = o.imu_acc_range_g > 0 ? lsbPer(o.imu_acc_range_g) : imuScale(header, true);
      const auto gyro = o.imu_gyro_range_dps > 0 ? lsbPer(o.imu_gyro_range_dps) : imuScale(header, false);
      if (!acc || !gyro) {
        const std::string which = acc ? "gyroscope" : gyro ? "accelerometer" : "accelerometer and gyroscope";
        throw FileError(file_.name(), "the header does not say the IMU's " + which +
                                          " full scale (no ImuAccelScale / ImuGyroScale entry or imu4_ACCEL_CONFIG / "
                                          "imu3_GYRO_CONFIG register); give it with --imu-range G,DPS (e.g. 8,1000 for ±8 g, ±1000 °/s)");
      }
      acc_scale_ = *acc;
      gyro_scale_ = *gyro;
    }
  }

  bool next(Batch& out) override {
    if (file_.atEnd()) return false;
    const std::size_t n = std::min<std::uint64_t>(kRecordsPerRead, file_.remaining() / 8);
    const std::uint64_t at = file_.offset();
    const auto data = file_.bytes(n * 8, "records");
    ++counts.packets;
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t a = bigEndian32(&data[8 * k]);
      const Timestamp t = file_.nanoseconds(unwrap(bigEndian32(&data[8 * k + 4])), at + 8 * k);
      if (!(a & 0x80000000u)) {
        imu_words_ = 0;
        if (a & 0x400u) {
          ++counts.triggers;
          continue;
        }
        const int y = static_cast<int>((a & 0x7FC00000u) >> 22), x = static_cast<int>((a & 0x003FF000u) >> 12);
        if (x >= info.width || y >= info.height)
          file_.fail(at + 8 * k, "event at (" + std::to_string(x) + ", " + std::to_string(y) + ") outside the " +
                                     std::to_string(info.width) + "x" + std::to_string(info.height) + " sensor");
        if (options_.read_events)
          out.events.push_back({t, static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(info.height - 1 - y), (a & 0x800u) != 0});
      } else if (a & 0x800u) {
        const int type = static_cast<int>((a >> 28) & 0x7u);
        const auto value = static_cast<std::int16_t>((a >> 12) & 0xFFFFu);
        if (type != imu_words_) {  // out of sequence: a partial sample is lost
          imu_words_ = 0;
          if (type != 0) continue;
        }
        if (imu_words_ == 0) imu_t_ = t;
        imu_raw_[static_cast<std::size_t>(type)] = value;
        if (++imu_words_ == 7) {
          ImuSample s;
          s.t = imu_t_;
          s.acc = kGravity / acc_scale_ * Eigen::Vector3d(imu_raw_[0], imu_raw_[1], imu_raw_[2]);
          s.gyro = kDegToRad / gyro_scale_ * Eigen::Vector3d(imu_raw_[4], imu_raw_[5], imu_raw_[6]);
          out.imu.push_back(s);
          imu_words_ = 0;
        }
      } else {
        imu_words_ = 0;  // APS readout
      }
    }
    return true;
  }

 private:
  // jAER's 32-bit µs timestamps wrap every 71.6 minutes (read unsigned: a step back by
  // more than half the range is a wrap).
  std::int64_t unwrap(std::uint32_t ts) {
    std::int64_t us = static_cast<std::int64_t>(ts) + wraps_ * (std::int64_t{1} << 32);
    if (has_last_ && us < last_us_ - (std::int64_t{1} << 31)) {
      ++wraps_;
      us += std::int64_t{1} << 32;
    }
    has_last_ = true;
    last_us_ = us;
    return us;
  }

  // Whether any IMU word is in the file (the first 64k records tell for DAVIS files).
  bool scanForImu() {
    const std::size_t n = std::min<std::uint64_t>(65536, file_.remaining() / 8);
    const auto data = file_.bytes(n * 8, "records");
    file_.seek(data_start_);
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t a = bigEndian32(&data[8 * k]);
      if ((a & 0x80000000u) && (a & 0x800u)) return true;
    }
    return false;
  }

  File file_;
  AedatOptions options_;
  std::uint64_t data_start_ = 0;
  double acc_scale_ = 0, gyro_scale_ = 0;  // LSB per g, per °/s
  std::int64_t wraps_ = 0, last_us_ = 0;
  bool has_last_ = false;
  int imu_words_ = 0;
  Timestamp imu_t_ = 0;
  std::array<double, 7> imu_raw_{};
};

}  // namespace

std::unique_ptr<Reader> openAedat2(const std::filesystem::path& path, const AedatOptions& o) {
  return std::make_unique<Aedat2Reader>(path, o);
}

}  // namespace efio::aedat::detail
