#include "efio/plugins/rosbag/rosbag_writer.hpp"

#include <algorithm>

#include <rosbag/bag.h>

#include "efio/plugins/rosmsg/batch_encoder.hpp"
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
    encodeBatch<Wire::ros1>(
        batch, s.width, s.height, s.topics, [&](Timestamp t) { return s.header(t); },
        [&](const std::string& topic, const RosType& type, Timestamp t, std::vector<std::uint8_t> bytes) {
          s.put(topic, type, t, std::move(bytes));
        });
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
