#pragma once
// What the three AEDAT readers share: a file read in bounded pieces with the offset kept
// for error messages, and the interface the source batches from.
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "efio/core/error.hpp"
#include "efio/imu/noise.hpp"
#include "efio/plugins/aedat/aedat_source.hpp"

namespace efio::aedat::detail {

using imu::kGravity;  // m/s² per g
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

class File {
 public:
  explicit File(const std::filesystem::path& path) : name_(path.string()), in_(path, std::ios::binary) {
    if (!in_) throw FileError(name_, "cannot open");
    in_.seekg(0, std::ios::end);
    size_ = static_cast<std::uint64_t>(in_.tellg());
    in_.seekg(0);
  }
  const std::string& name() const { return name_; }
  std::uint64_t offset() { return static_cast<std::uint64_t>(in_.tellg()); }
  std::uint64_t size() const { return size_; }
  std::uint64_t remaining() { return size_ - offset(); }
  bool atEnd() { return offset() >= size_; }
  void seek(std::uint64_t at) { in_.seekg(static_cast<std::streamoff>(at)); }

  /// Exactly n bytes, or a "truncated" error naming what was being read.
  void read(void* out, std::size_t n, const char* what) {
    const std::uint64_t at = offset();
    if (remaining() < n)
      throw FileError(name_, "truncated at byte " + std::to_string(at) + ": " + what + " needs " + std::to_string(n) +
                                 " bytes, " + std::to_string(remaining()) + " left");
    in_.read(static_cast<char*>(out), static_cast<std::streamsize>(n));
    if (!in_) throw FileError(name_, "read error at byte " + std::to_string(at));
  }
  std::vector<std::uint8_t> bytes(std::size_t n, const char* what) {
    std::vector<std::uint8_t> b(n);
    read(b.data(), n, what);
    return b;
  }
  /// One header line, without its '\n'.
  std::string line() {
    std::string s;
    std::getline(in_, s);
    if (in_.bad()) throw FileError(name_, "read error in the header");
    if (in_.eof()) in_.clear();
    return s;
  }

  [[noreturn]] void fail(std::uint64_t at, const std::string& what) const {
    throw FileError(name_, "byte " + std::to_string(at) + ": " + what);
  }

  /// A file's µs as efio's ns; beyond ±292 years the ns do not fit in 64 bits.
  Timestamp nanoseconds(std::int64_t us, std::uint64_t at) const {
    constexpr std::int64_t kLimit = std::numeric_limits<std::int64_t>::max() / 1000;
    if (us > kLimit || us < -kLimit) fail(at, "timestamp " + std::to_string(us) + " µs out of range");
    return us * 1000;
  }

 private:
  std::string name_;
  std::ifstream in_;
  std::uint64_t size_ = 0;
};

template <class T>
T littleEndian(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));  // the supported targets (x86-64, aarch64) are little-endian
  return v;
}
inline std::uint32_t bigEndian32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
}

class Reader {
 public:
  virtual ~Reader() = default;
  /// Appends the next packet's events, IMU samples and frames, in file order; false at
  /// the end of the data.
  virtual bool next(Batch& out) = 0;
  SourceInfo info;
  AedatCounts counts;
};

std::unique_ptr<Reader> openAedat2(const std::filesystem::path& path, const AedatOptions& o);
std::unique_ptr<Reader> openAedat31(const std::filesystem::path& path, const AedatOptions& o);
std::unique_ptr<Reader> openAedat4(const std::filesystem::path& path, const AedatOptions& o);

/// The sensor size a header names ("DAVIS240", "DAVIS346", ...), when it names one.
inline std::pair<int, int> sensorSizeFromName(const std::string& text) {
  if (text.find("DAVIS346") != std::string::npos) return {346, 260};
  if (text.find("DAVIS240") != std::string::npos) return {240, 180};
  if (text.find("DAVIS128") != std::string::npos || text.find("DVS128") != std::string::npos) return {128, 128};
  return {0, 0};
}

}  // namespace efio::aedat::detail
