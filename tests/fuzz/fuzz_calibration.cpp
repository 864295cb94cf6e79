// libFuzzer: any bytes as a calibration file (Kalibr or ze YAML, ECD calib.txt) and as an
// IMU noise file. Only an efio::Error may come out.
#include "efio/io/calibration.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto path = efio::fuzz::scratch("calibration.yaml");
  efio::fuzz::write(path, data, size);
  try {
    efio::io::readRig(path.string());
  } catch (const efio::Error&) {
  }
  try {
    efio::io::detail::readImuNoiseFile(path.string());
  } catch (const efio::Error&) {
  }
  return 0;
}
