#pragma once
// The storage layer of a ROS 2 bag, below the message decoding: one file's topics, and its
// messages (still serialised) in time order. SQLite (.db3) and MCAP (.mcap) implement it.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "efio/core/time.hpp"

namespace efio::bag::ros2 {

struct StoredTopic {
  std::string name, type, serialization_format;
};

struct StoredMessage {
  std::size_t topic = 0;  ///< index into Storage::topics()
  Timestamp time = 0;     ///< when the recorder received it (ns)
  std::vector<std::uint8_t> data;
};

class Storage {
 public:
  virtual ~Storage() = default;
  virtual const std::vector<StoredTopic>& topics() const = 0;
  /// From now on next() gives, from the start of the file, the messages of these topics.
  virtual void select(const std::vector<std::size_t>& topics) = 0;
  /// The next selected message in time order; false at the end.
  virtual bool next(StoredMessage& message) = 0;
  /// The earliest message of one topic, if any (for the sensor size).
  virtual std::optional<std::vector<std::uint8_t>> first(std::size_t topic) = 0;
};

/// Opens a SQLite (.db3) bag file read-only; throws a FileError naming it.
std::unique_ptr<Storage> openSqlite(const std::string& path);
/// Opens an MCAP (.mcap) bag file; throws a FileError naming it.
std::unique_ptr<Storage> openMcap(const std::string& path);

}  // namespace efio::bag::ros2
