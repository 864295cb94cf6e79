#pragma once
// A Source for ROS1 bags laid out like the Event Camera Dataset bags:
//   /dvs/events       dvs_msgs/EventArray
//   /dvs/image_raw    sensor_msgs/Image (mono8, mono16, rgb8, bgr8, rgba8, bgra8 -> grey)
//   /dvs/imu          sensor_msgs/Imu
//   /optitrack/davis  geometry_msgs/PoseStamped (ground truth, optional)
// Read through Debian's rosbag_storage; message bytes are decoded by efio (ros_messages.hpp).
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "efio/core/source.hpp"

namespace efio::bag {

struct Topics {
  std::string events = "/dvs/events";
  std::string image = "/dvs/image_raw";
  std::string imu = "/dvs/imu";
  std::string pose = "/optitrack/davis";
};

struct RosbagOptions {
  Topics topics;
  int width = 0;   ///< sensor size; 0: from the event messages, else the first image
  int height = 0;
  Duration batch_duration = milliseconds(50);  ///< of bag time
  bool read_events = true;
  bool read_frames = true;
  bool tolerate_disorder = false;  ///< drop and count samples going back in time
};

class RosbagSource final : public Source {
 public:
  explicit RosbagSource(const std::filesystem::path& path, RosbagOptions options = {});
  ~RosbagSource() override;
  RosbagSource(const RosbagSource&) = delete;
  RosbagSource& operator=(const RosbagSource&) = delete;

  const SourceInfo& info() const override { return info_; }
  std::optional<Batch> next() override;
  DropCounts dropped() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  SourceInfo info_;
};

}  // namespace efio::bag
