// Writes a ROS 2 bag file in MCAP (https://mcap.dev/spec), profile "ros2": Header, the
// Schema and Channel of each topic before its first message, Messages in Chunks
// (compressed with LZ4 frames or Zstd, or stored), Data End, a summary section repeating
// the Schemas and Channels (where readers find the topics), Footer, magic. No message or
// chunk indexes and no CRCs (0: not computed, which the format allows).
#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>

#include "efio/core/error.hpp"
#include "storage_writer.hpp"

namespace efio::bag::ros2 {

namespace {

constexpr char kMagic[] = "\x89MCAP0\r\n";
constexpr std::uint8_t kHeader = 0x01, kFooter = 0x02, kSchema = 0x03, kChannel = 0x04, kMessage = 0x05, kChunk = 0x06,
                       kDataEnd = 0x0F;

// One record's content.
class Content {
 public:
  template <class T>
  Content& pod(T v) {
    const std::size_t at = bytes.size();
    bytes.resize(at + sizeof(T));
    std::memcpy(bytes.data() + at, &v, sizeof(T));
    return *this;
  }
  Content& string(const std::string& s) {
    pod(static_cast<std::uint32_t>(s.size()));
    bytes.insert(bytes.end(), s.begin(), s.end());
    return *this;
  }
  Content& raw(const std::uint8_t* data, std::size_t n) {
    bytes.insert(bytes.end(), data, data + n);
    return *this;
  }
  std::vector<std::uint8_t> bytes;
};

void appendRecord(std::vector<std::uint8_t>& out, std::uint8_t op, const std::vector<std::uint8_t>& content) {
  const auto length = static_cast<std::uint64_t>(content.size());
  const std::size_t at = out.size();
  out.resize(at + 9);
  out[at] = op;
  std::memcpy(out.data() + at + 1, &length, 8);
  out.insert(out.end(), content.begin(), content.end());
}

class McapWriter final : public StorageWriter {
 public:
  McapWriter(const std::filesystem::path& file, std::string compression, std::size_t chunk_bytes)
      : file_(file.string()), compression_(std::move(compression)), chunk_bytes_(std::max<std::size_t>(chunk_bytes, 1)) {
    if (compression_ != "" && compression_ != "lz4" && compression_ != "zstd")
      throw ConfigError("MCAP compression '" + compression_ + "': use lz4, zstd or none");
    out_.open(file_, std::ios::binary | std::ios::trunc);
    if (!out_) throw FileError(file_, "cannot create");
    out_.write(kMagic, 8);
    offset_ = 8;
    record(kHeader, Content().string("ros2").string("efio").bytes);
  }

  void addTopic(std::uint16_t id, const std::string& name, const std::string& type, const std::string& definition) override {
    Content schema;
    schema.pod(id).string(type).string("ros2msg").string(definition);
    Content channel;
    channel.pod(id).pod(id).string(name).string("cdr").pod(std::uint32_t{0});  // schema id = topic id; no metadata
    definitions_.push_back({kSchema, schema.bytes});
    definitions_.push_back({kChannel, channel.bytes});
    record(kSchema, schema.bytes);
    record(kChannel, channel.bytes);
  }

  void write(std::uint16_t topic, Timestamp t, const std::vector<std::uint8_t>& bytes) override {
    Content m;
    m.pod(topic).pod(sequence_++).pod(static_cast<std::uint64_t>(t)).pod(static_cast<std::uint64_t>(t)).raw(bytes.data(), bytes.size());
    appendRecord(chunk_, kMessage, m.bytes);
    chunk_start_ = std::min(chunk_start_, static_cast<std::uint64_t>(t));
    chunk_end_ = std::max(chunk_end_, static_cast<std::uint64_t>(t));
    if (chunk_.size() >= chunk_bytes_) flushChunk();
  }

  void close() override {
    if (!out_.is_open()) return;
    flushChunk();
    record(kDataEnd, Content().pod(std::uint32_t{0}).bytes);
    const std::uint64_t summary = offset_;
    for (const auto& [op, content] : definitions_) record(op, content);
    record(kFooter, Content().pod(summary).pod(std::uint64_t{0}).pod(std::uint32_t{0}).bytes);
    out_.write(kMagic, 8);
    out_.close();
    if (!out_) throw FileError(file_, "cannot write ROS 2 bag (MCAP)");
  }

 private:
  void record(std::uint8_t op, const std::vector<std::uint8_t>& content) {
    std::vector<std::uint8_t> r;
    appendRecord(r, op, content);
    out_.write(reinterpret_cast<const char*>(r.data()), static_cast<std::streamsize>(r.size()));
    if (!out_) throw FileError(file_, "cannot write ROS 2 bag (MCAP)");
    offset_ += r.size();
  }

  void flushChunk() {
    if (chunk_.empty()) return;
    std::vector<std::uint8_t> packed;
    if (compression_ == "zstd") {
      packed.resize(ZSTD_compressBound(chunk_.size()));
      const std::size_t n = ZSTD_compress(packed.data(), packed.size(), chunk_.data(), chunk_.size(), 3);
      if (ZSTD_isError(n)) throw FileError(file_, std::string("Zstd: ") + ZSTD_getErrorName(n));
      packed.resize(n);
    } else if (compression_ == "lz4") {
      packed.resize(LZ4F_compressFrameBound(chunk_.size(), nullptr));
      const std::size_t n = LZ4F_compressFrame(packed.data(), packed.size(), chunk_.data(), chunk_.size(), nullptr);
      if (LZ4F_isError(n)) throw FileError(file_, std::string("LZ4: ") + LZ4F_getErrorName(n));
      packed.resize(n);
    } else {
      packed = chunk_;
    }
    Content c;
    c.pod(chunk_start_).pod(chunk_end_).pod(static_cast<std::uint64_t>(chunk_.size())).pod(std::uint32_t{0});
    c.string(compression_).pod(static_cast<std::uint64_t>(packed.size())).raw(packed.data(), packed.size());
    record(kChunk, c.bytes);
    chunk_.clear();
    chunk_start_ = std::numeric_limits<std::uint64_t>::max();
    chunk_end_ = 0;
  }

  std::string file_, compression_;
  std::size_t chunk_bytes_;
  std::ofstream out_;
  std::uint64_t offset_ = 0;
  std::uint32_t sequence_ = 0;
  std::vector<std::uint8_t> chunk_;  // the records of the chunk being filled
  std::uint64_t chunk_start_ = std::numeric_limits<std::uint64_t>::max(), chunk_end_ = 0;
  std::vector<std::pair<std::uint8_t, std::vector<std::uint8_t>>> definitions_;  // for the summary
};

}  // namespace

std::unique_ptr<StorageWriter> createMcap(const std::filesystem::path& file, const std::string& compression,
                                          std::size_t chunk_bytes) {
  return std::make_unique<McapWriter>(file, compression, chunk_bytes);
}

}  // namespace efio::bag::ros2
