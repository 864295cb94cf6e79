#pragma once
// A Source for ROS 2 bags: a bag folder (metadata.yaml naming its files and their
// storage) or one of its files, stored in SQLite (.db3) or MCAP (.mcap). Messages are
// CDR-serialised event_camera_msgs/msg/EventPacket (evt3, libcaer_cmp, mono) or dvs_msgs/msg/EventArray,
// sensor_msgs/msg/Imu, sensor_msgs/msg/Image and geometry_msgs/msg/PoseStamped (ground
// truth), decoded by the same code as ROS 1 bags (plugins/rosmsg); topics are chosen as
// there (ECD names, else by type, else Topics). Read one message at a time: memory bounded.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "efio/core/source.hpp"
#include "efio/plugins/rosmsg/message_decoder.hpp"

namespace efio::bag {

struct Ros2BagOptions {
  Topics topics;
  int width = 0;   ///< sensor size; 0: from the event messages, else the first image
  int height = 0;
  Duration batch_duration = milliseconds(50);  ///< of recording time
  bool read_events = true;
  bool read_frames = true;
  bool tolerate_disorder = false;  ///< drop and count samples going back in time
};

class Ros2BagSource final : public Source {
 public:
  explicit Ros2BagSource(const std::filesystem::path& path, Ros2BagOptions options = {});
  ~Ros2BagSource() override;
  Ros2BagSource(const Ros2BagSource&) = delete;
  Ros2BagSource& operator=(const Ros2BagSource&) = delete;

  /// A folder holding metadata.yaml, or a SQLite or MCAP file.
  static bool detect(const std::filesystem::path& path);

  const SourceInfo& info() const override { return info_; }
  std::optional<Batch> next() override;
  DropCounts dropped() const override;
  /// The topics read (after the automatic choice), empty for a stream the bag lacks.
  const Topics& topics() const;
  /// The storage of the bag's files ("sqlite3", "mcap") and the files read, in order.
  const std::string& storage() const;
  const std::vector<std::filesystem::path>& files() const;
  const PacketCounts& packetCounts() const;
  /// The external triggers of the batch next() returned last (on the events' clock).
  const std::vector<io::ExternalTrigger>& triggers() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  SourceInfo info_;
};

}  // namespace efio::bag
