#pragma once
// The live DAVIS camera over libusb, without libcaer or ROS: finds the camera, checks its
// firmware and logic, writes the default configuration (protocol.hpp), streams with several
// asynchronous bulk transfers on a USB thread into a bounded queue, decodes on the caller's
// thread and adjusts the exposure. Stops the camera (the reverse start sequence) on
// destruction. Unplugging ends the stream with a DeviceError.
#include <atomic>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "efio/core/auto_exposure.hpp"
#include "efio/core/source.hpp"
#include "efio/plugins/davis/decoder.hpp"

namespace efio::davis {

struct DavisOptions {
  std::string serial;           ///< the camera's serial number; empty: the only one plugged in
  DeviceSettings device;        ///< exposure, frame interval, IMU scales
  AutoExposureParams auto_exposure;
  ImuAxisMap imu_axes;
  Duration batch_duration = milliseconds(20);
  int transfers = 8;                       ///< bulk transfers in flight
  std::size_t transfer_bytes = 8192;
  std::size_t queue_transfers = 1024;      ///< bounded queue between the USB thread and next() (8 MiB)
  Duration data_timeout = milliseconds(2000);  ///< no data for this long is an error
  std::filesystem::path raw_out;           ///< also write the raw byte stream here (for --raw-in)
  const std::atomic<bool>* stop = nullptr; ///< set (by a SIGINT handler, say) to end the stream
};

/// A plugged-in DAVIS, as USB enumerates it.
struct DeviceDescription {
  int bus = 0, address = 0;
  std::uint16_t product = 0;
  std::string serial;   ///< empty when the device could not be opened to read it
  int firmware = 0;     ///< low byte of bcdDevice
  std::string open_error;  ///< why it could not be opened, when it could not
};
std::vector<DeviceDescription> listDavisDevices();

/// Live counts, beyond the decoder's.
struct UsbCounts {
  std::uint64_t transfers = 0;
  std::uint64_t dropped_transfers = 0;  ///< the queue was full: next() was not called fast enough
  std::uint64_t exposure_changes = 0;
};

class DavisSource final : public Source {
 public:
  explicit DavisSource(const DavisOptions& options = {});
  ~DavisSource() override;
  DavisSource(const DavisSource&) = delete;
  DavisSource& operator=(const DavisSource&) = delete;

  const SourceInfo& info() const override { return info_; }
  std::optional<Batch> next() override;
  const DecoderCounts& counts() const;
  UsbCounts usbCounts() const;
  ChipInfo chip() const;
  const std::vector<Trigger>& triggers() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  SourceInfo info_;
};

}  // namespace efio::davis
