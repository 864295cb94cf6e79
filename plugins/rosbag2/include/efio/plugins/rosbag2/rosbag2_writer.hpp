#pragma once
// Writes measurements to a ROS 2 bag folder (metadata.yaml and NAME_0.db3 or NAME_0.mcap,
// as `ros2 bag record` does), CDR-serialised, in the ECD layout of topics:
// dvs_msgs/msg/EventArray, sensor_msgs/msg/Image (mono8), sensor_msgs/msg/Imu,
// geometry_msgs/msg/PoseStamped. Events go into EventArrays of less than
// kEventMessageSpan each, recorded at their last event's time.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "efio/core/source.hpp"
#include "efio/plugins/rosmsg/message_decoder.hpp"

namespace efio::bag {

struct Ros2BagWriterOptions {
  std::string storage = "sqlite3";  ///< or "mcap"
  std::string compression;          ///< MCAP chunks: "" (stored), "lz4" or "zstd"
  Topics topics = kEcdTopics;
  std::size_t chunk_bytes = std::size_t{1} << 20;  ///< MCAP: messages per chunk, uncompressed
};

class Ros2BagWriter {
 public:
  /// Creates the folder `path`, which must not exist yet.
  Ros2BagWriter(const std::filesystem::path& path, int width, int height, Ros2BagWriterOptions options = {});
  ~Ros2BagWriter();
  Ros2BagWriter(const Ros2BagWriter&) = delete;
  Ros2BagWriter& operator=(const Ros2BagWriter&) = delete;

  void write(const Batch& batch);
  /// Writes one message already CDR-serialised (the encoders of plugins/rosmsg/messages.hpp).
  void writeMessage(const std::string& topic, const RosType& type, Timestamp t, const std::vector<std::uint8_t>& bytes);
  /// Completes the bag file and writes metadata.yaml.
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace efio::bag
