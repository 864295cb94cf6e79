#pragma once
// The storage layer of a ROS 2 bag written by efio: topics, then messages already
// serialised, in the order written. SQLite (.db3) and MCAP (.mcap) implement it.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "efio/core/time.hpp"

namespace efio::bag::ros2 {

class StorageWriter {
 public:
  virtual ~StorageWriter() = default;
  /// A topic, its id (1, 2, ...), ROS 2 type name and message definition (.msg text).
  virtual void addTopic(std::uint16_t id, const std::string& name, const std::string& type, const std::string& definition) = 0;
  /// One CDR message of a topic added before, received at t.
  virtual void write(std::uint16_t topic, Timestamp t, const std::vector<std::uint8_t>& bytes) = 0;
  /// Completes the file; throws a FileError naming it when it cannot.
  virtual void close() = 0;
};

/// A new SQLite file in rosbag2's schema.
std::unique_ptr<StorageWriter> createSqlite(const std::filesystem::path& file);
/// A new MCAP file of the ros2 profile, its messages in chunks of about `chunk_bytes`
/// compressed with `compression` ("", "lz4" or "zstd").
std::unique_ptr<StorageWriter> createMcap(const std::filesystem::path& file, const std::string& compression,
                                          std::size_t chunk_bytes);

}  // namespace efio::bag::ros2
