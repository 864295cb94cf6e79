#pragma once
// A Source for iniVation's AEDAT files, told apart by their first line:
//   AEDAT 2.0 (jAER):    "#!AER-DAT2.0", big-endian DAVIS address words: events, IMU
//   AEDAT 3.1 (libcaer): "#!AER-DAT3.1", packets: polarity, frames, IMU6
//   AEDAT 4.0 (DV):      "#!AER-DAT4.0", LZ4/Zstd FlatBuffer packets: EVTS, FRME, IMUS, TRIG
// Read packet by packet (memory bounded by one packet plus one batch). Units: timestamps
// from the file's µs to ns, IMU from g and °/s to m/s² and rad/s, frames to 8-bit gray.
// docs/data-formats.md has the layouts.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "efio/core/source.hpp"

namespace efio::aedat {

enum class Version { Aedat2, Aedat31, Aedat4 };

struct AedatOptions {
  int width = 0;   ///< sensor size when the file does not say (0: from the file)
  int height = 0;
  Duration batch_duration = milliseconds(50);  ///< of file time
  bool read_events = true;
  bool read_frames = true;
  bool tolerate_disorder = false;  ///< drop and count samples going back in time
  /// The IMU's full scale (±g, ±°/s) for an AEDAT 2.0 file; 0: from its header, which
  /// must then say (a file with IMU words and no readable scale is refused).
  double imu_acc_range_g = 0;
  double imu_gyro_range_dps = 0;
};

/// What one file held, beyond the streams (for efio_inspect).
struct AedatCounts {
  std::size_t packets = 0;
  std::size_t triggers = 0;         ///< external triggers and special events (not a stream of efio's)
  std::size_t skipped_packets = 0;  ///< packets of types efio does not read
};

class AedatSource final : public Source {
 public:
  explicit AedatSource(const std::filesystem::path& path, AedatOptions options = {});
  ~AedatSource() override;
  AedatSource(const AedatSource&) = delete;
  AedatSource& operator=(const AedatSource&) = delete;

  /// The version from the file's first line, or nullopt when it is no AEDAT file.
  static std::optional<Version> detect(const std::filesystem::path& path);

  const SourceInfo& info() const override { return info_; }
  std::optional<Batch> next() override;
  DropCounts dropped() const override { return dropped_; }
  Version version() const { return version_; }
  const AedatCounts& counts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  SourceInfo info_;
  Version version_;
  DropCounts dropped_;
};

}  // namespace efio::aedat
