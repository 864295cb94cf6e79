#include "efio/plugins/rosbag/rosbag_writer.hpp"

#include <algorithm>

#include <rosbag/bag.h>

#include "efio/plugins/rosmsg/messages.hpp"
#include "raw_message.hpp"

namespace efio::bag {

struct RosbagWriter::Impl {
  std::string path;
  ::rosbag::Bag bag;
  int width, height;
  Topics topics;
  std::uint32_t seq = 0;
  bool open = false;

  void put(const std::string& topic, const RosType& type, Timestamp t, std::vector<std::uint8_t> bytes) {
    detail::RawMessage m{type.name, type.md5, type.definition, std::move(bytes)};
    ros::Time stamp;
    stamp.fromNSec(static_cast<std::uint64_t>(std::max<Timestamp>(t, 1)));  // ROS time 0 is invalid
    bag.write(topic, stamp, m);
  }
  Header header(Timestamp t) { return {seq++, t, "dvs"}; }
};

RosbagWriter::RosbagWriter(const std::filesystem::path& path, int width, int height, Topics topics)
    : impl_(std::make_unique<Impl>()) {
  auto& s = *impl_;
  s.path = path.string();
  s.width = width;
  s.height = height;
  s.topics = std::move(topics);
  try {
    s.bag.open(s.path, ::rosbag::bagmode::Write);
  } catch (const ::rosbag::BagException& e) {
    throw FileError(s.path, std::string("cannot write ROS bag: ") + e.what());
  }
  s.open = true;
}

RosbagWriter::~RosbagWriter() {
  try {
    close();
  } catch (const std::exception&) {
    // destructors must not throw; call close() to see the error
  }
}

void RosbagWriter::write(const Batch& batch) {
  auto& s = *impl_;
  try {
    for (const auto& [begin, end] : eventSlices(batch.events, kEventMessageSpan)) {
      EventArrayMsg m;
      m.header = s.header(batch.events[end - 1].t);
      m.height = static_cast<std::uint32_t>(s.height);
      m.width = static_cast<std::uint32_t>(s.width);
      m.events.assign(batch.events.begin() + static_cast<std::ptrdiff_t>(begin),
                      batch.events.begin() + static_cast<std::ptrdiff_t>(end));
      s.put(s.topics.events, kEventArrayType, m.header.stamp, encode(m));
    }
    for (const auto& x : batch.imu) {
      ImuMsg m;
      m.header = s.header(x.t);
      m.linear_acceleration = x.acc;
      m.angular_velocity = x.gyro;
      s.put(s.topics.imu, kImuType, x.t, encode(m));
    }
    for (const auto& f : batch.frames) {
      ImageMsg m;
      m.header = s.header(f.t);
      m.height = static_cast<std::uint32_t>(f.image.rows);
      m.width = static_cast<std::uint32_t>(f.image.cols);
      m.encoding = "mono8";
      m.step = m.width;
      const cv::Mat c = f.image.isContinuous() ? f.image : f.image.clone();
      m.data.assign(c.data, c.data + c.total());
      s.put(s.topics.image, kImageType, f.t, encode(m));
    }
    for (const auto& g : batch.ground_truth) {
      PoseStampedMsg m;
      m.header = s.header(g.t);
      m.position = g.pose.translation();
      m.orientation = g.pose.quaternion();
      s.put(s.topics.pose, kPoseStampedType, g.t, encode(m));
    }
  } catch (const ::rosbag::BagException& e) {
    throw FileError(s.path, std::string("cannot write ROS bag: ") + e.what());
  }
}

void RosbagWriter::writeMessage(const std::string& topic, const RosType& type, Timestamp t,
                                std::vector<std::uint8_t> bytes) {
  try {
    impl_->put(topic, type, t, std::move(bytes));
  } catch (const ::rosbag::BagException& e) {
    throw FileError(impl_->path, std::string("cannot write ROS bag: ") + e.what());
  }
}

void RosbagWriter::close() {
  auto& s = *impl_;
  if (!s.open) return;
  s.open = false;
  try {
    s.bag.close();
  } catch (const ::rosbag::BagException& e) {
    throw FileError(s.path, std::string("cannot write ROS bag: ") + e.what());
  }
}

}  // namespace efio::bag
