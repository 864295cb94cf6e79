#pragma once
// Checks a ROS 1 bag's record structure before rosbag_storage reads it. rosbag_storage
// trusts the lengths in the file: a corrupt length makes it allocate up to 4 GiB or read
// past its buffers (found by tests/fuzz/fuzz_rosbag). Every record is
//   int32 header_len, header (fields: int32 len, "name=value"), int32 data_len, data
// and a chunk's data holds such records again (when stored uncompressed); the index
// records after a chunk give the offsets of its messages, which rosbag_storage reads as
// record headers without a check. So are two other offsets: the bag header's index_pos
// (where the connection records begin) and each chunk info record's chunk_pos.
#include <cstdint>
#include <cstring>
#include <fstream>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "efio/core/error.hpp"

namespace efio::bag::detail {

class BagStructure {
 public:
  /// Largest uncompressed chunk accepted (rosbag writes 768 KiB chunks by default).
  static constexpr std::uint32_t kMaxChunk = 256u << 20;

  explicit BagStructure(const std::string& path) : path_(path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FileError(path, "cannot open file");
    in.seekg(0, std::ios::end);
    const auto size = static_cast<std::uint64_t>(in.tellg());
    in.seekg(0);
    constexpr std::uint64_t kMagic = 13;
    char magic[kMagic] = {};
    in.read(magic, kMagic);
    // rosbag_storage takes any "#ROS… V2.0" line for a bag and then trusts the lengths
    // this class checks (fuzz_rosbag: "#ROSB\277\273 V2.0", a heap overflow in ros::Header).
    if (!in || std::string_view(magic, kMagic) != "#ROSBAG V2.0\n")
      throw FileError(path, "not a ROS bag of version 2.0 (the first line is not '#ROSBAG V2.0')");
    std::uint64_t at = kMagic;
    std::vector<char> header, data;
    std::set<std::uint32_t> messages;  // where the last uncompressed chunk's messages begin
    bool chunk_known = false;
    std::set<std::uint64_t> records, chunks;  // where top-level records and chunks begin
    std::vector<std::pair<std::uint64_t, std::uint64_t>> chunk_refs;  // (chunk info record, its chunk_pos)
    std::uint64_t index_pos = 0;
    while (at < size) {
      records.insert(at);
      const std::uint32_t header_len = length(in, at, size, "record header length");
      header.resize(header_len);
      read(in, header.data(), header_len);
      const std::uint8_t op = fields(header, at + 4);
      const std::uint64_t data_at = at + 4 + header_len;
      const std::uint32_t data_len = length(in, data_at, size, "record data length");
      if (op == kChunk) {
        chunks.insert(at);
        const std::string compression = field(header, "compression");
        const std::uint32_t chunk_size = number<std::uint32_t>(header, "size", at + 4);
        if (chunk_size > kMaxChunk) fail(at, "chunk of " + std::to_string(chunk_size) + " bytes (limit " + std::to_string(kMaxChunk) + ")");
        if (compression == "none") {
          if (chunk_size != data_len) fail(at, "uncompressed chunk of " + std::to_string(chunk_size) + " bytes holds " + std::to_string(data_len));
          data.resize(data_len);
          read(in, data.data(), data_len);
          messages = inner(data, data_at + 4);
          chunk_known = true;
        } else {
          in.seekg(static_cast<std::streamoff>(data_at + 4 + data_len));
          chunk_known = false;
        }
      } else if (op == kIndexData) {
        // Entries of 12 bytes: time (8) and the offset of a message in the chunk before.
        data.resize(data_len);
        read(in, data.data(), data_len);
        const std::uint32_t count = number<std::uint32_t>(header, "count", at + 4);
        if (data_len / 12 < count) fail(at, "index of " + std::to_string(count) + " entries in " + std::to_string(data_len) + " bytes");
        for (std::uint32_t k = 0; chunk_known && k < count; ++k) {
          std::uint32_t offset;
          std::memcpy(&offset, data.data() + 12 * k + 8, 4);
          if (!messages.count(offset))
            fail(data_at + 4 + 12 * k, "index entry at byte " + std::to_string(offset) + " of its chunk, where no message begins");
        }
      } else if (op == kConnection) {
        // Its data is a header too (topic, type, md5sum, definition), which ros::Header
        // parses as trustingly (fuzz_rosbag: a heap overflow in readConnectionRecord).
        data.resize(data_len);
        read(in, data.data(), data_len);
        fields(data, data_at + 4, false);
      } else {
        if (op == kBagHeader) index_pos = number<std::uint64_t>(header, "index_pos", at + 4);
        if (op == kChunkInfo) chunk_refs.emplace_back(at, number<std::uint64_t>(header, "chunk_pos", at + 4));
        in.seekg(static_cast<std::streamoff>(data_at + 4 + data_len));
      }
      at = data_at + 4 + data_len;
    }
    // 0 is an unindexed bag, which rosbag_storage reports itself.
    if (index_pos != 0 && !records.count(index_pos))
      fail(kMagic, "index position " + std::to_string(index_pos) + ", where no record begins");
    for (const auto& [info, chunk_pos] : chunk_refs)
      if (!chunks.count(chunk_pos)) fail(info, "chunk info for byte " + std::to_string(chunk_pos) + ", where no chunk begins");
  }

 private:
  static constexpr std::uint8_t kMessageData = 0x02, kBagHeader = 0x03, kIndexData = 0x04, kChunk = 0x05, kChunkInfo = 0x06,
                                 kConnection = 0x07;

  [[noreturn]] void fail(std::uint64_t at, const std::string& what) const {
    throw FileError(path_, "cannot read ROS bag (truncated or corrupt?): byte " + std::to_string(at) + ": " + what);
  }
  void read(std::ifstream& in, char* out, std::size_t n) const {
    in.read(out, static_cast<std::streamsize>(n));
    if (!in) throw FileError(path_, "read error");
  }
  std::uint32_t length(std::ifstream& in, std::uint64_t at, std::uint64_t size, const char* what) const {
    if (size - at < 4) fail(at, std::string(what) + " cut short");
    unsigned char b[4];
    read(in, reinterpret_cast<char*>(b), 4);
    const std::uint32_t n = std::uint32_t{b[0]} | (std::uint32_t{b[1]} << 8) | (std::uint32_t{b[2]} << 16) | (std::uint32_t{b[3]} << 24);
    if (n > size - at - 4) fail(at, std::string(what) + " " + std::to_string(n) + " beyond the end of the file");
    return n;
  }
  // Checks the header's field lengths; returns its op code (0 when absent, which only a
  // connection's data may be).
  std::uint8_t fields(const std::vector<char>& h, std::uint64_t at, bool need_op = true) const {
    std::uint8_t op = 0;
    bool has_op = false;
    for (std::size_t i = 0; i < h.size();) {
      if (h.size() - i < 4) fail(at + i, "header field length cut short");
      std::uint32_t n;
      std::memcpy(&n, h.data() + i, 4);
      if (n > h.size() - i - 4) fail(at + i, "header field of " + std::to_string(n) + " bytes beyond its header");
      const std::string_view f(h.data() + i + 4, n);
      const auto eq = f.find('=');
      if (eq == std::string_view::npos) fail(at + i, "header field without '='");
      if (f.substr(0, eq) == "op") {
        if (f.size() != eq + 2) fail(at + i, "op field of " + std::to_string(f.size() - eq - 1) + " bytes");
        op = static_cast<std::uint8_t>(f[eq + 1]);
        has_op = true;
      }
      i += 4 + n;
    }
    if (need_op && !has_op) fail(at, "record without an op field");
    return op;
  }
  static std::string field(const std::vector<char>& h, std::string_view name) {
    for (std::size_t i = 0; i + 4 <= h.size();) {
      std::uint32_t n;
      std::memcpy(&n, h.data() + i, 4);
      const std::string_view f(h.data() + i + 4, n);
      if (f.size() > name.size() && f.substr(0, name.size()) == name && f[name.size()] == '=')
        return std::string(f.substr(name.size() + 1));
      i += 4 + n;
    }
    return {};
  }
  // A little-endian integer field (4 or 8 bytes) of a record header.
  template <class T>
  T number(const std::vector<char>& h, std::string_view name, std::uint64_t at) const {
    const std::string v = field(h, name);
    if (v.size() != sizeof(T)) fail(at, "field '" + std::string(name) + "' is not " + std::to_string(sizeof(T)) + " bytes");
    T x;
    std::memcpy(&x, v.data(), sizeof(T));
    return x;
  }
  // The records inside an uncompressed chunk; returns where its messages begin.
  std::set<std::uint32_t> inner(const std::vector<char>& d, std::uint64_t at) const {
    std::set<std::uint32_t> messages;
    std::vector<char> h;
    for (std::size_t i = 0; i < d.size();) {
      auto len = [&](std::size_t j, const char* what) {
        if (d.size() - j < 4) fail(at + j, std::string(what) + " cut short");
        std::uint32_t n;
        std::memcpy(&n, d.data() + j, 4);
        if (n > d.size() - j - 4) fail(at + j, std::string(what) + " " + std::to_string(n) + " beyond its chunk");
        return n;
      };
      const std::uint32_t header_len = len(i, "record header length");
      h.assign(d.data() + i + 4, d.data() + i + 4 + header_len);
      const std::uint8_t op = fields(h, at + i + 4);
      const std::size_t data_at = i + 4 + header_len;
      const std::uint32_t data_len = len(data_at, "record data length");
      if (op == kConnection) {
        h.assign(d.data() + data_at + 4, d.data() + data_at + 4 + data_len);
        fields(h, at + data_at + 4, false);
      }
      if (op == kMessageData) messages.insert(static_cast<std::uint32_t>(i));
      i = data_at + 4 + data_len;
    }
    return messages;
  }

  std::string path_;
};

}  // namespace efio::bag::detail
