#pragma once
// A Source for ROS1 bags, by default laid out like the Event Camera Dataset bags:
//   /dvs/events       dvs_msgs/EventArray, or event_camera_msgs/EventPacket (evt3, libcaer_cmp, mono)
//   /dvs/image_raw    sensor_msgs/Image (mono8, mono16, rgb8, bgr8, rgba8, bgra8 -> grey)
//   /dvs/imu          sensor_msgs/Imu
//   /optitrack/davis  geometry_msgs/PoseStamped (ground truth, optional)
// A stream whose ECD topic is absent is the bag's one topic of that type (the current ROS
// drivers publish /event_camera/events), or the topic named in Topics.
// Read through Debian's rosbag_storage; message bytes are decoded by efio (plugins/rosmsg).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "efio/core/source.hpp"
#include "efio/plugins/rosmsg/message_decoder.hpp"

namespace efio::bag {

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
  /// The topics read (after the automatic choice), empty for a stream the bag lacks.
  const Topics& topics() const;
  const PacketCounts& packetCounts() const;
  /// The external triggers of the batch next() returned last (on the events' clock).
  const std::vector<io::ExternalTrigger>& triggers() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  SourceInfo info_;
};

}  // namespace efio::bag
