#include "efio/plugins/rosbag/rosbag_source.hpp"

#include <map>
#include <tuple>

#include <rosbag/bag.h>
#include <rosbag/view.h>

#include "bag_structure.hpp"
#include "raw_message.hpp"

namespace efio::bag {
namespace fs = std::filesystem;

struct RosbagSource::Impl {
  std::string path;
  RosbagOptions options;
  ::rosbag::Bag bag;
  std::unique_ptr<::rosbag::View> view;
  ::rosbag::View::iterator it;
  std::optional<Timestamp> batch_end;
  std::optional<MessageDecoder> decoder;
  Topics topics;  // resolved
  int width = 0, height = 0;

  [[noreturn]] void failBag(const std::exception& e) const {
    throw FileError(path, std::string("cannot read ROS bag (truncated or corrupt?): ") + e.what());
  }

  void decode(const ::rosbag::MessageInstance& m, Batch& b) {
    std::vector<std::uint8_t> bytes(m.size());
    ros::serialization::OStream stream(bytes.data(), static_cast<std::uint32_t>(bytes.size()));
    m.write(stream);
    decoder->decode(Wire::ros1, m.getTopic(), bytes.data(), bytes.size(), b);
  }
};

RosbagSource::RosbagSource(const fs::path& path, RosbagOptions options) : impl_(std::make_unique<Impl>()) {
  auto& s = *impl_;
  s.path = path.string();
  s.options = options;
  if (options.batch_duration <= 0) throw ConfigError("RosbagSource: batch_duration must be positive");
  info_.name = s.path;
  std::map<std::string, std::string> types;  // topic -> datatype
  detail::BagStructure{s.path};  // before rosbag_storage trusts the file's lengths
  try {
    s.bag.open(s.path, ::rosbag::bagmode::Read);
    ::rosbag::View all(s.bag);
    for (const auto* c : all.getConnections()) types[c->topic] = c->datatype;
  } catch (const std::exception& e) {
    s.failBag(e);
  }
  TopicChoice choice = chooseTopics(types, options.topics, options.read_events, options.read_frames, s.path, info_);
  s.topics = choice.topics;
  const Topics& t = s.topics;

  s.width = options.width;
  s.height = options.height;
  try {
    if (s.width <= 0 || s.height <= 0) {  // the sensor size from the first event array, else image
      for (const std::string& topic : {t.events, t.image}) {
        if (topic.empty()) continue;
        ::rosbag::View first(s.bag, ::rosbag::TopicQuery(topic));
        const auto it = first.begin();  // the iterator owns the message instance
        if (it == first.end()) continue;
        const ::rosbag::MessageInstance& m = *it;
        std::vector<std::uint8_t> bytes(m.size());
        ros::serialization::OStream stream(bytes.data(), static_cast<std::uint32_t>(bytes.size()));
        m.write(stream);
        try {
          std::tie(s.width, s.height) = statedSensorSize(Wire::ros1, bytes.data(), bytes.size());
        } catch (const DecodeError& e) {
          throw DataError(s.path + ": topic '" + topic + "' message 0: " + e.what());
        }
        if (s.width > 0 && s.height > 0) break;
      }
    }
    if (s.width <= 0 || s.height <= 0) {
      s.width = 240;
      s.height = 180;
    }
    s.view = std::make_unique<::rosbag::View>(s.bag, ::rosbag::TopicQuery(choice.selected));
    s.it = s.view->begin();
  } catch (const ::rosbag::BagException& e) {
    s.failBag(e);
  }
  info_.width = s.width;
  info_.height = s.height;
  s.decoder.emplace(s.path, std::move(choice), s.width, s.height, options.tolerate_disorder);
}

RosbagSource::~RosbagSource() = default;

std::optional<Batch> RosbagSource::next() {
  auto& s = *impl_;
  Batch b;
  s.decoder->clearTriggers();
  try {
    if (s.it == s.view->end()) return std::nullopt;
    const Timestamp start = static_cast<Timestamp>(s.it->getTime().toNSec());
    if (!s.batch_end || start >= *s.batch_end) s.batch_end = start + s.options.batch_duration;
    while (s.it != s.view->end() && static_cast<Timestamp>(s.it->getTime().toNSec()) < *s.batch_end) {
      s.decode(*s.it, b);
      ++s.it;
    }
  } catch (const ::rosbag::BagException& e) {
    s.failBag(e);
  }
  *s.batch_end += s.options.batch_duration;
  return b;
}

DropCounts RosbagSource::dropped() const { return impl_->decoder->dropped(); }
const Topics& RosbagSource::topics() const { return impl_->topics; }
const PacketCounts& RosbagSource::packetCounts() const { return impl_->decoder->packetCounts(); }
const std::vector<io::ExternalTrigger>& RosbagSource::triggers() const { return impl_->decoder->triggers(); }

}  // namespace efio::bag
