#include "efio/plugins/rosbag2/rosbag2_writer.hpp"

#include <algorithm>
#include <fstream>
#include <limits>
#include <map>

#include <yaml-cpp/yaml.h>

#include "efio/core/error.hpp"
#include "efio/plugins/rosmsg/batch_encoder.hpp"
#include "storage_writer.hpp"

namespace efio::bag {
namespace fs = std::filesystem;

namespace {

struct TopicRecord {
  std::uint16_t id = 0;
  std::string type;
  std::uint64_t count = 0;
};

}  // namespace

struct Ros2BagWriter::Impl {
  fs::path folder, file;
  std::string storage;
  std::unique_ptr<ros2::StorageWriter> writer;
  int width = 0, height = 0;
  Topics topics;
  std::map<std::string, TopicRecord> records;  // by topic name
  Timestamp first = std::numeric_limits<Timestamp>::max(), last = std::numeric_limits<Timestamp>::min();
  bool open = false;

  void put(const std::string& topic, const RosType& type, Timestamp t, const std::vector<std::uint8_t>& bytes) {
    auto [it, added] = records.try_emplace(topic);
    TopicRecord& r = it->second;
    if (added) {
      if (records.size() > std::numeric_limits<std::uint16_t>::max())
        throw ConfigError(file.string() + ": more than 65535 topics");
      r.id = static_cast<std::uint16_t>(records.size());
      r.type = ros2Name(type);
      writer->addTopic(r.id, topic, r.type, type.definition);
    } else if (r.type != ros2Name(type)) {
      throw ConfigError(file.string() + ": topic '" + topic + "' written with type " + ros2Name(type) + " after " + r.type);
    }
    writer->write(r.id, t, bytes);
    ++r.count;
    first = std::min(first, t);
    last = std::max(last, t);
  }

  void writeMetadata() const {
    std::uint64_t total = 0;
    for (const auto& [name, r] : records) total += r.count;
    const Timestamp start = records.empty() ? 0 : first, duration = records.empty() ? 0 : last - first;
    YAML::Emitter y;
    y << YAML::BeginMap << YAML::Key << "rosbag2_bagfile_information" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "version" << YAML::Value << 8;
    y << YAML::Key << "storage_identifier" << YAML::Value << storage;
    y << YAML::Key << "duration" << YAML::Value << YAML::BeginMap << YAML::Key << "nanoseconds" << YAML::Value << duration
      << YAML::EndMap;
    y << YAML::Key << "starting_time" << YAML::Value << YAML::BeginMap << YAML::Key << "nanoseconds_since_epoch"
      << YAML::Value << start << YAML::EndMap;
    y << YAML::Key << "message_count" << YAML::Value << total;
    y << YAML::Key << "topics_with_message_count" << YAML::Value << YAML::BeginSeq;
    for (const auto& [name, r] : records) {
      y << YAML::BeginMap << YAML::Key << "topic_metadata" << YAML::Value << YAML::BeginMap;
      y << YAML::Key << "name" << YAML::Value << name << YAML::Key << "type" << YAML::Value << r.type;
      y << YAML::Key << "serialization_format" << YAML::Value << "cdr";
      y << YAML::Key << "offered_qos_profiles" << YAML::Value << "" << YAML::EndMap;
      y << YAML::Key << "message_count" << YAML::Value << r.count << YAML::EndMap;
    }
    y << YAML::EndSeq;
    y << YAML::Key << "compression_format" << YAML::Value << "" << YAML::Key << "compression_mode" << YAML::Value << "";
    y << YAML::Key << "relative_file_paths" << YAML::Value << YAML::BeginSeq << file.filename().string() << YAML::EndSeq;
    y << YAML::Key << "files" << YAML::Value << YAML::BeginSeq << YAML::BeginMap;
    y << YAML::Key << "path" << YAML::Value << file.filename().string();
    y << YAML::Key << "starting_time" << YAML::Value << YAML::BeginMap << YAML::Key << "nanoseconds_since_epoch"
      << YAML::Value << start << YAML::EndMap;
    y << YAML::Key << "duration" << YAML::Value << YAML::BeginMap << YAML::Key << "nanoseconds" << YAML::Value << duration
      << YAML::EndMap;
    y << YAML::Key << "message_count" << YAML::Value << total << YAML::EndMap << YAML::EndSeq;
    y << YAML::EndMap << YAML::EndMap;
    const fs::path meta = folder / "metadata.yaml";
    std::ofstream out(meta);
    out << y.c_str() << "\n";
    if (!out) throw FileError(meta.string(), "cannot write");
  }
};

Ros2BagWriter::Ros2BagWriter(const fs::path& path, int width, int height, Ros2BagWriterOptions options)
    : impl_(std::make_unique<Impl>()) {
  auto& s = *impl_;
  if (options.storage != "sqlite3" && options.storage != "mcap")
    throw ConfigError("ROS 2 bag storage '" + options.storage + "': use sqlite3 or mcap");
  if (options.storage == "sqlite3" && !options.compression.empty())
    throw ConfigError("ROS 2 bag compression '" + options.compression + "' is for MCAP chunks, not sqlite3");
  s.folder = path;
  s.storage = options.storage;
  s.file = path / (path.filename().string() + (s.storage == "mcap" ? "_0.mcap" : "_0.db3"));
  s.width = width;
  s.height = height;
  s.topics = std::move(options.topics);
  if (fs::exists(path)) throw FileError(path.string(), "exists already: a ROS 2 bag is written to a new folder");
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec) throw FileError(path.string(), "cannot create the bag folder: " + ec.message());
  s.writer = s.storage == "mcap" ? ros2::createMcap(s.file, options.compression, options.chunk_bytes) : ros2::createSqlite(s.file);
  s.open = true;
}

Ros2BagWriter::~Ros2BagWriter() {
  try {
    close();
  } catch (const std::exception&) {
    // destructors must not throw; call close() to see the error
  }
}

void Ros2BagWriter::write(const Batch& batch) {
  auto& s = *impl_;
  if (!s.open) throw ConfigError(s.folder.string() + ": ROS 2 bag written after close()");
  encodeBatch<Wire::cdr>(
      batch, s.width, s.height, s.topics, [](Timestamp t) { return Header{0, t, "dvs"}; },
      [&](const std::string& topic, const RosType& type, Timestamp t, const std::vector<std::uint8_t>& bytes) {
        s.put(topic, type, t, bytes);
      });
}

void Ros2BagWriter::writeMessage(const std::string& topic, const RosType& type, Timestamp t,
                                 const std::vector<std::uint8_t>& bytes) {
  if (!impl_->open) throw ConfigError(impl_->folder.string() + ": ROS 2 bag written after close()");
  impl_->put(topic, type, t, bytes);
}

void Ros2BagWriter::close() {
  auto& s = *impl_;
  if (!s.open) return;
  s.open = false;
  s.writer->close();
  s.writeMetadata();
}

}  // namespace efio::bag
