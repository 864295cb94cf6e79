#pragma once
// Opens a recorded dataset as a Source, telling the format from the path: an ECD folder,
// an AEDAT 2.0 / 3.1 / 4.0 file (first line "#!AER-DAT..."), a Prophesee RAW file ("% " header
// lines), a ROS bag (a file starting with "#ROSBAG V2.0", when efio was built with the rosbag
// plugin), or a ROS 2 bag (a folder with metadata.yaml, or its SQLite or MCAP file; the rosbag2
// plugin), or an HDF5 file in the MVSEC, DSEC or M3ED layout (the hdf5 plugin).
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

#include "options.hpp"
#include "efio/core/error.hpp"
#include "efio/core/source.hpp"
#include "efio/plugins/aedat/aedat_source.hpp"
#include "efio/plugins/ecd/ecd_source.hpp"
#include "efio/plugins/prophesee/raw_source.hpp"
#ifdef EFIO_HAVE_ROSBAG
#include "efio/plugins/rosbag/rosbag_source.hpp"
#endif
#ifdef EFIO_HAVE_ROSBAG2
#include "efio/plugins/rosbag2/rosbag2_source.hpp"
#endif
#ifdef EFIO_HAVE_HDF5
#include "efio/plugins/hdf5/hdf5_source.hpp"
#endif

namespace efio::examples {

struct DatasetOptions {
  int width = 0, height = 0;  ///< sensor size when the data does not say (0: automatic)
  bool read_events = true;
  bool read_frames = true;
  /// false: the frames' timestamps without their images where the format lets it save the
  /// decoding (ECD's PNGs); for a mode that uses the frames as its clock only.
  bool decode_frames = true;
  bool tolerate_disorder = false;
  double imu_acc_range_g = 0, imu_gyro_range_dps = 0;  ///< IMU full scale where the file does not say (AEDAT 2.0)
  /// A ROS bag's topics (--events-topic, ...); empty: the ECD names, else the one of its type.
  std::string events_topic, imu_topic, image_topic, pose_topic;
};

/// The options "--events-topic", "--imu-topic", "--image-topic", "--pose-topic": the field
/// each sets, or nullptr for another option.
inline std::string* topicOption(const std::string& option, DatasetOptions& o) {
  if (option == "--events-topic") return &o.events_topic;
  if (option == "--imu-topic") return &o.imu_topic;
  if (option == "--image-topic") return &o.image_topic;
  if (option == "--pose-topic") return &o.pose_topic;
  return nullptr;
}

/// "--imu-range G,DPS": the IMU's full scale, ±G g and ±DPS °/s.
inline void parseImuRange(const std::string& v, DatasetOptions& o) {
  // Both numbers whole ("8x,1000" is refused, not read as 8) and positive.
  const auto number = [](std::string_view text, double& out) { return wholeNumber(text, out) && out > 0; };
  const auto comma = v.find(',');
  double g = 0, dps = 0;
  if (comma == std::string::npos || !number(std::string_view(v).substr(0, comma), g) ||
      !number(std::string_view(v).substr(comma + 1), dps))
    throw ConfigError("--imu-range takes G,DPS: the accelerometer's and the gyroscope's full scale (e.g. 8,1000), not '" + v + "'");
  o.imu_acc_range_g = g;
  o.imu_gyro_range_dps = dps;
}

inline std::string fileMagic(const std::filesystem::path& path, std::size_t n) {
  std::ifstream in(path, std::ios::binary);
  std::string magic(n, '\0');
  in.read(magic.data(), static_cast<std::streamsize>(n));
  magic.resize(static_cast<std::size_t>(in.gcount()));
  return magic;
}

// The options every source plugin shares, copied from the program's.
template <class PluginOptions>
PluginOptions pluginOptions(const DatasetOptions& o) {
  PluginOptions p;
  p.width = o.width;
  p.height = o.height;
  p.read_events = o.read_events;
  p.read_frames = o.read_frames;
  p.tolerate_disorder = o.tolerate_disorder;
  if constexpr (requires { p.decode_frames; }) p.decode_frames = o.decode_frames;
  if constexpr (requires { p.topics; }) p.topics = {o.events_topic, o.image_topic, o.imu_topic, o.pose_topic};
  if constexpr (requires { p.imu_acc_range_g; }) {
    p.imu_acc_range_g = o.imu_acc_range_g;
    p.imu_gyro_range_dps = o.imu_gyro_range_dps;
  }
  return p;
}

inline std::unique_ptr<Source> openDataset(const std::filesystem::path& path, const DatasetOptions& o = {}) {
  namespace fs = std::filesystem;
  if (!fs::exists(path)) throw FileError(path.string(), "no such file or directory");
  const bool ros2 = fs::is_directory(path) ? fs::is_regular_file(path / "metadata.yaml")
                                           : fileMagic(path, 16) == std::string("SQLite format 3", 16) ||
                                                 fileMagic(path, 8) == "\x89MCAP0\r\n";
  if (ros2) {
#ifdef EFIO_HAVE_ROSBAG2
    return std::make_unique<bag::Ros2BagSource>(path, pluginOptions<bag::Ros2BagOptions>(o));
#else
    throw ConfigError(path.string() + ": a ROS 2 bag, but efio was built without the rosbag2 plugin "
                      "(install libsqlite3-dev and reconfigure)");
#endif
  }
  if (fs::is_directory(path)) {
    if (!ecd::EcdSource::looksLikeEcdFolder(path))
      throw FileError(path.string(), "not a dataset: an ECD folder holds events.txt, imu.txt and images.txt, "
                                     "a ROS 2 bag folder metadata.yaml");
    return std::make_unique<ecd::EcdSource>(path, pluginOptions<ecd::EcdOptions>(o));
  }
  if (aedat::AedatSource::detect(path)) return std::make_unique<aedat::AedatSource>(path, pluginOptions<aedat::AedatOptions>(o));
  if (prophesee::RawSource::detect(path)) return std::make_unique<prophesee::RawSource>(path, pluginOptions<prophesee::RawOptions>(o));
  if (fileMagic(path, 8) == "\x89HDF\r\n\x1a\n") {
#ifdef EFIO_HAVE_HDF5
    return std::make_unique<hdf5::Hdf5Source>(path, pluginOptions<hdf5::Hdf5Options>(o));
#else
    throw ConfigError(path.string() + ": an HDF5 file, but efio was built without the hdf5 plugin "
                      "(install libhdf5-dev and reconfigure)");
#endif
  }
  if (fileMagic(path, 13) == "#ROSBAG V2.0\n") {
#ifdef EFIO_HAVE_ROSBAG
    return std::make_unique<bag::RosbagSource>(path, pluginOptions<bag::RosbagOptions>(o));
#else
    throw ConfigError(path.string() + ": a ROS bag, but efio was built without the rosbag plugin "
                      "(install librosbag-storage-dev and reconfigure)");
#endif
  }
  throw FileError(path.string(), "unknown dataset format (expected an ECD folder, an AEDAT file, a Prophesee RAW file, a ROS bag, "
                                   "a ROS 2 bag or an HDF5 file)");
}

}  // namespace efio::examples
