#pragma once
// Writes measurements to a ROS1 bag in the ECD layout (dvs_msgs/EventArray, sensor_msgs/
// Image mono8, sensor_msgs/Imu, geometry_msgs/PoseStamped), for exchanging data with ROS
// tools. Events go into EventArrays of less than
// kEventMessageSpan each, recorded at their last event's time.
#include <filesystem>
#include <memory>

#include "efio/core/source.hpp"
#include "efio/plugins/rosmsg/messages.hpp"
#include "efio/plugins/rosbag/rosbag_source.hpp"

namespace efio::bag {

class RosbagWriter {
 public:
  RosbagWriter(const std::filesystem::path& path, int width, int height, Topics topics = kEcdTopics);
  ~RosbagWriter();
  RosbagWriter(const RosbagWriter&) = delete;
  RosbagWriter& operator=(const RosbagWriter&) = delete;

  void write(const Batch& batch);
  /// Writes one message already serialised (see plugins/rosmsg/messages.hpp for the encoders).
  void writeMessage(const std::string& topic, const RosType& type, Timestamp t, std::vector<std::uint8_t> bytes);
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace efio::bag
