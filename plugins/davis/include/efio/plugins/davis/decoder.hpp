#pragma once
// Decodes the DAVIS byte stream (the concatenated bulk-IN payloads) into events, IMU
// samples, APS frames and external triggers. Independent of USB: feed it chunks of any
// size (a 16-bit word may straddle two). Corrupt input never throws: what cannot be used
// is counted in DecoderCounts and the decoder carries on with the next word.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "efio/core/source.hpp"
#include "efio/plugins/davis/protocol.hpp"

namespace efio::davis {

/// How an IMU axis of efio's body frame is taken from the MPU's: body[i] = sign[i] *
/// mpu[axis[i]]. The default is that of the DAVIS ROS driver (rpg_dvs_ros): (−x, +y, −z).
struct ImuAxisMap {
  std::array<int, 3> axis{0, 1, 2};
  std::array<double, 3> sign{-1.0, 1.0, -1.0};
};

struct DecoderOptions {
  Chip chip = Chip::Davis240;
  // Orientation, as the device's ORIENTATION parameters report it.
  bool dvs_swap_xy = false;
  bool aps_swap_xy = false, aps_flip_x = false, aps_flip_y = false;
  bool imu_flip_x = false, imu_flip_y = false, imu_flip_z = false;
  ImuAxisMap imu_axes;              ///< applied after the flips, to accelerometer and gyroscope
  double adc_clock_mhz = 30.0;      ///< for exposures given in ADC cycles only
  Timestamp time_offset = 0;        ///< efio time = device µs × 1000 + offset (ns)
};

enum class TriggerKind { InputFalling, InputRising, InputPulse, GeneratorFalling, GeneratorRising };
struct Trigger {
  Timestamp t = 0;
  TriggerKind kind = TriggerKind::InputRising;
  friend bool operator==(const Trigger&, const Trigger&) = default;
};

struct DecoderCounts {
  std::uint64_t bytes = 0, words = 0;
  std::uint64_t events = 0, imu_samples = 0, frames = 0, triggers = 0;
  std::uint64_t timestamp_wraps = 0, timestamp_resets = 0;
  // Dropped or ignored:
  std::uint64_t bad_addresses = 0;      ///< event outside the sensor
  std::uint64_t row_only_glitches = 0;  ///< a row address without any column after it
  std::uint64_t incomplete_imu = 0;     ///< IMU samples without all their bytes
  std::uint64_t invalid_frames = 0;     ///< frames with a wrong column or row count
  std::uint64_t stray_words = 0;        ///< words out of their context (data outside a frame or IMU sample)
  std::uint64_t unknown_words = 0;      ///< reserved or unknown codes
  std::uint64_t time_went_back = 0;     ///< measurements older than their stream's last (corrupt time)
  std::uint64_t time_out_of_range = 0;  ///< device time beyond what 64-bit ns hold

  std::uint64_t dropped() const {
    return bad_addresses + incomplete_imu + invalid_frames + stray_words + unknown_words + time_went_back + time_out_of_range;
  }
};

class DavisDecoder {
 public:
  explicit DavisDecoder(const DecoderOptions& options = {});

  /// Decodes `bytes`, appending to `out` (events, imu, frames) and to `triggers` if given.
  void feed(std::span<const std::uint8_t> bytes, Batch& out, std::vector<Trigger>* triggers = nullptr);

  const DecoderCounts& counts() const { return counts_; }
  const DecoderOptions& options() const { return options_; }
  /// Output size (after a swap of the axes).
  int width() const { return dvs_width_; }
  int height() const { return dvs_height_; }

 private:
  void word(std::uint16_t w, Batch& out, std::vector<Trigger>* triggers);
  void special(std::uint16_t code, Batch& out, std::vector<Trigger>* triggers);
  void misc8(std::uint16_t data);
  void apsSample(std::uint16_t value);
  void endImu(Batch& out);
  void endFrame(Batch& out);
  std::int64_t time64() const { return (overflow_ << 31) | static_cast<std::int64_t>(timestamp_); }
  /// µs since the stream began, resets included.
  std::int64_t deviceUs() const { return epoch_us_ + time64(); }
  bool now(Timestamp& t);  ///< the current efio time, false when out of range

  DecoderOptions options_;
  DecoderCounts counts_;
  int dvs_width_ = 0, dvs_height_ = 0;  // output size
  int columns_ = 0, rows_ = 0;          // the APS array as read out
  bool odd_pending_ = false;
  std::uint8_t odd_byte_ = 0;

  // Time
  std::uint32_t wrap_add_ = 0, timestamp_ = 0;
  std::int64_t overflow_ = 0, epoch_us_ = 0;
  Timestamp last_event_t_ = INT64_MIN, last_imu_t_ = INT64_MIN, last_frame_t_ = INT64_MIN;

  // DVS
  int last_y_ = -1;
  bool row_without_column_ = false;

  // IMU
  bool in_imu_ = false;
  int imu_count_ = 0;
  std::array<std::uint8_t, 14> imu_bytes_{};
  int accel_code_ = 1, gyro_code_ = 1, imu_sensors_ = 7;  // bit 0 temperature, 1 gyroscope, 2 accelerometer

  // APS
  bool in_frame_ = false, frame_ok_ = true, signal_read_ = false;
  std::array<int, 2> count_x_{}, count_y_{};
  std::vector<std::uint16_t> reset_, pixels_;
  std::int64_t frame_start_us_ = 0, exposure_start_us_ = -1, exposure_end_us_ = -1;
  std::uint32_t exposure_cycles_ = 0;
  int exposure_chunks_ = 0;
};

}  // namespace efio::davis
