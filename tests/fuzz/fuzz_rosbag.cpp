// libFuzzer: any bytes as a ROS bag (events, IMU, frames topics). Only an efio::Error may
// come out: rosbag_storage's own exceptions must be turned into one by the plugin.
#include "efio/core/memory_source.hpp"
#include "efio/plugins/rosbag/rosbag_source.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto path = efio::fuzz::scratch("input.bag");
  efio::fuzz::write(path, data, size);
  try {
    efio::bag::RosbagSource source(path);
    efio::readAll(source);
  } catch (const efio::Error&) {
  }
  return 0;
}
