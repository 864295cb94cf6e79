#include "efio/plugins/davis/decoder.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core.hpp>

#include "efio/imu/noise.hpp"

namespace efio::davis {

namespace {
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
constexpr std::int64_t kMaxDeviceUs = std::numeric_limits<std::int64_t>::max() / 1000 - 1;
constexpr int kReset = 0, kSignal = 1;
// APS: a reset value this low, or a signal of 0, means the pixel saw too much light.
constexpr int kSaturatedReset = 384, kAdcMax = 1023;

// Special event codes (word code 0).
enum : std::uint16_t {
  kTimestampReset = 1,
  kInputFalling = 2,
  kInputRising = 3,
  kInputPulse = 4,
  kImuStart = 5,
  kImuEnd = 7,
  kFrameStartGlobal = 8,
  kFrameStartRolling = 9,
  kFrameEnd = 10,
  kResetColumnStart = 11,
  kSignalColumnStart = 12,
  kColumnEnd = 13,
  kExposureStart = 14,
  kExposureEnd = 15,
  kGeneratorFalling = 16,
  kGeneratorRising = 17,
};

std::int16_t bigEndian16(const std::uint8_t* p) { return static_cast<std::int16_t>((p[0] << 8) | p[1]); }
}  // namespace

DavisDecoder::DavisDecoder(const DecoderOptions& options) : options_(options) {
  const ChipInfo chip = chipInfo(options.chip);
  columns_ = chip.width;
  rows_ = chip.height;
  dvs_width_ = options.dvs_swap_xy ? chip.height : chip.width;
  dvs_height_ = options.dvs_swap_xy ? chip.width : chip.height;
  reset_.assign(static_cast<std::size_t>(columns_ * rows_), 0);
  pixels_.assign(reset_.size(), 0);
}

bool DavisDecoder::now(Timestamp& t) {
  const std::int64_t us = deviceUs();
  if (us > kMaxDeviceUs) {
    ++counts_.time_out_of_range;
    return false;
  }
  t = us * 1000 + options_.time_offset;
  return true;
}

void DavisDecoder::feed(std::span<const std::uint8_t> bytes, Batch& out, std::vector<Trigger>* triggers) {
  counts_.bytes += bytes.size();
  std::size_t i = 0;
  if (odd_pending_ && !bytes.empty()) {  // the word straddling the previous chunk
    word(static_cast<std::uint16_t>(odd_byte_ | (bytes[0] << 8)), out, triggers);
    odd_pending_ = false;
    i = 1;
  }
  for (; i + 1 < bytes.size(); i += 2) word(static_cast<std::uint16_t>(bytes[i] | (bytes[i + 1] << 8)), out, triggers);
  if (i < bytes.size()) {
    odd_byte_ = bytes[i];
    odd_pending_ = true;
  }
}

void DavisDecoder::word(std::uint16_t w, Batch& out, std::vector<Trigger>* triggers) {
  ++counts_.words;
  if (w & 0x8000u) {
    timestamp_ = wrap_add_ + (w & 0x7FFFu);
    return;
  }
  const std::uint16_t code = (w >> 12) & 7u, data = w & 0xFFFu;
  switch (code) {
    case 0:
      special(data, out, triggers);
      return;
    case 1:  // row address
      if (row_without_column_) ++counts_.row_only_glitches;
      last_y_ = data;
      row_without_column_ = true;
      return;
    case 2:
    case 3: {  // column address with polarity: an event
      if (last_y_ < 0) {
        ++counts_.stray_words;
        return;
      }
      row_without_column_ = false;
      int x = data, y = last_y_;
      if (options_.dvs_swap_xy) std::swap(x, y);
      if (x >= dvs_width_ || y >= dvs_height_) {
        ++counts_.bad_addresses;
        return;
      }
      Timestamp t;
      if (!now(t)) return;
      if (t < last_event_t_) {
        ++counts_.time_went_back;
        return;
      }
      last_event_t_ = t;
      out.events.push_back({t, static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), code == 3});
      ++counts_.events;
      return;
    }
    case 4:  // APS ADC sample, 10 bit (the DAVIS240's external ADC is read shifted by one)
      apsSample(options_.chip == Chip::Davis240 ? static_cast<std::uint16_t>((data & 0x3FFu) << 1) : data & 0x3FFu);
      return;
    case 5:
      misc8(data);
      return;
    case 6:  // misc 10 bit: sub 0 is a 10-bit piece of the exposure, in ADC cycles
      if (((data >> 10) & 3u) != 0) {
        ++counts_.unknown_words;
      } else if (!in_frame_ || exposure_chunks_ >= 3) {
        ++counts_.stray_words;
      } else {
        exposure_cycles_ |= std::uint32_t{data & 0x3FFu} << (10 * exposure_chunks_++);
      }
      return;
    case 7: {  // timestamp wrap: data × 2^15 µs
      const std::uint64_t sum = std::uint64_t{wrap_add_} + 0x8000ull * data;
      if (sum > static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max())) {
        ++overflow_;
        wrap_add_ = static_cast<std::uint32_t>(sum - (1ull << 31));
      } else {
        wrap_add_ = static_cast<std::uint32_t>(sum);
      }
      timestamp_ = wrap_add_;
      ++counts_.timestamp_wraps;
      return;
    }
  }
}

void DavisDecoder::special(std::uint16_t code, Batch& out, std::vector<Trigger>* triggers) {
  const auto stray = [&](bool in_context) {  // a word that only means something inside a frame or IMU sample
    if (!in_context) ++counts_.stray_words;
    return !in_context;
  };
  auto trigger = [&](TriggerKind kind) {
    Timestamp t;
    if (!now(t)) return;
    if (triggers) triggers->push_back({t, kind});
    ++counts_.triggers;
  };
  switch (code) {
    case kTimestampReset:
      // The device clock restarts at 0; efio time continues from where it was.
      epoch_us_ += time64();
      wrap_add_ = timestamp_ = 0;
      overflow_ = 0;
      if (in_imu_) ++counts_.incomplete_imu;
      if (in_frame_) ++counts_.invalid_frames;
      in_imu_ = in_frame_ = false;
      ++counts_.timestamp_resets;
      return;
    case kInputFalling: return trigger(TriggerKind::InputFalling);
    case kInputRising: return trigger(TriggerKind::InputRising);
    case kInputPulse: return trigger(TriggerKind::InputPulse);
    case kGeneratorFalling: return trigger(TriggerKind::GeneratorFalling);
    case kGeneratorRising: return trigger(TriggerKind::GeneratorRising);
    case kImuStart:
      if (in_imu_) ++counts_.incomplete_imu;
      in_imu_ = true;
      imu_count_ = 0;
      return;
    case kImuEnd:
      if (stray(in_imu_)) return;
      endImu(out);
      in_imu_ = false;
      return;
    case kFrameStartGlobal:
    case kFrameStartRolling:
      if (in_frame_) ++counts_.invalid_frames;
      in_frame_ = true;
      frame_ok_ = true;
      signal_read_ = false;
      count_x_ = {0, 0};
      count_y_ = {0, 0};
      frame_start_us_ = deviceUs();
      exposure_start_us_ = exposure_end_us_ = -1;
      exposure_cycles_ = 0;
      exposure_chunks_ = 0;
      return;
    case kFrameEnd:
      if (stray(in_frame_)) return;
      endFrame(out);
      in_frame_ = false;
      return;
    case kResetColumnStart:
    case kSignalColumnStart:
      if (stray(in_frame_)) return;
      signal_read_ = code == kSignalColumnStart;
      count_y_[signal_read_ ? kSignal : kReset] = 0;
      return;
    case kColumnEnd: {
      if (stray(in_frame_)) return;
      const int k = signal_read_ ? kSignal : kReset;
      if (count_y_[k] != rows_) frame_ok_ = false;
      ++count_x_[k];
      return;
    }
    case kExposureStart:
    case kExposureEnd:
      if (stray(in_frame_)) return;
      (code == kExposureStart ? exposure_start_us_ : exposure_end_us_) = deviceUs();
      return;
    default:
      ++counts_.unknown_words;
      return;
  }
}

void DavisDecoder::misc8(std::uint16_t data) {
  const unsigned sub = (data >> 8) & 0xFu, byte = data & 0xFFu;
  switch (sub) {
    case 0:  // an IMU data byte
      if (!in_imu_ || imu_count_ >= 14) {
        ++counts_.stray_words;
        return;
      }
      imu_bytes_[static_cast<std::size_t>(imu_count_++)] = static_cast<std::uint8_t>(byte);
      return;
    case 1:
    case 2:  // APS region-of-interest bytes: efio reads full frames only, the size is the chip's
      return;
    case 3:  // IMU scale and the sensors present
      accel_code_ = static_cast<int>((byte >> 2) & 3u);
      gyro_code_ = static_cast<int>(byte & 3u);
      imu_sensors_ = static_cast<int>((byte >> 5) & 7u);
      return;
    default:
      ++counts_.unknown_words;
  }
}

void DavisDecoder::endImu(Batch& out) {
  const bool temp = imu_sensors_ & 1, gyro = imu_sensors_ & 2, accel = imu_sensors_ & 4;
  const int expected = (accel ? 6 : 0) + (temp ? 2 : 0) + (gyro ? 6 : 0);
  if (!accel || !gyro || imu_count_ != expected) {  // efio needs both; a short sample lost bytes
    ++counts_.incomplete_imu;
    return;
  }
  const std::uint8_t* p = imu_bytes_.data();
  const double accel_lsb_per_g = 65536.0 / (4.0 * (1 << accel_code_));
  const double gyro_lsb_per_dps = 65536.0 / (500.0 * (1 << gyro_code_));
  Eigen::Vector3d acc, rate;
  for (int i = 0; i < 3; ++i) acc[i] = bigEndian16(p + 2 * i) / accel_lsb_per_g * imu::kGravity;
  const std::uint8_t* g = p + 6 + (temp ? 2 : 0);
  for (int i = 0; i < 3; ++i) rate[i] = bigEndian16(g + 2 * i) / gyro_lsb_per_dps * kDegToRad;
  const bool flip[3] = {options_.imu_flip_x, options_.imu_flip_y, options_.imu_flip_z};
  for (int i = 0; i < 3; ++i)
    if (flip[i]) acc[i] = -acc[i], rate[i] = -rate[i];
  ImuSample s;
  if (!now(s.t)) return;
  if (s.t <= last_imu_t_) {
    ++counts_.time_went_back;
    return;
  }
  const auto& m = options_.imu_axes;
  for (int i = 0; i < 3; ++i) {
    s.acc[i] = m.sign[i] * acc[m.axis[i]];
    s.gyro[i] = m.sign[i] * rate[m.axis[i]];
  }
  last_imu_t_ = s.t;
  out.imu.push_back(s);
  ++counts_.imu_samples;
}

void DavisDecoder::apsSample(std::uint16_t value) {
  const int k = signal_read_ ? kSignal : kReset;
  if (!in_frame_ || count_x_[k] >= columns_ || count_y_[k] >= rows_) {
    if (in_frame_) frame_ok_ = false;
    ++counts_.stray_words;
    return;
  }
  const std::size_t i = static_cast<std::size_t>(count_y_[k]) * static_cast<std::size_t>(columns_) +
                        static_cast<std::size_t>(count_x_[k]);
  ++count_y_[k];
  if (k == kReset) {
    reset_[i] = value;
    return;
  }
  const int reset = reset_[i], signal = value;
  const int v = (reset < kSaturatedReset || signal == 0) ? kAdcMax : std::clamp(reset - signal, 0, kAdcMax);
  pixels_[i] = static_cast<std::uint16_t>(v << 6);  // 16-bit depth
}

void DavisDecoder::endFrame(Batch& out) {
  if (!frame_ok_ || count_x_[kReset] != columns_ || count_x_[kSignal] != columns_) {
    ++counts_.invalid_frames;
    return;
  }
  Frame f;
  std::int64_t start = frame_start_us_, end = deviceUs();
  if (exposure_start_us_ >= 0 && exposure_end_us_ >= exposure_start_us_) {
    start = exposure_start_us_;
    end = exposure_end_us_;
  } else if (exposure_chunks_ > 0 && options_.adc_clock_mhz > 0) {
    end = start + std::llround(exposure_cycles_ / options_.adc_clock_mhz);
  }
  if (end > start) f.exposure = (end - start) * 1000;
  // The frame's time is the middle of its exposure.
  const std::int64_t mid = start + (end - start) / 2;
  if (mid > kMaxDeviceUs) {
    ++counts_.time_out_of_range;
    return;
  }
  f.t = mid * 1000 + options_.time_offset;
  if (f.t <= last_frame_t_) {
    ++counts_.time_went_back;
    return;
  }
  // Read out column by column; the orientation flags say how that maps to the image.
  const int out_w = options_.aps_swap_xy ? rows_ : columns_, out_h = options_.aps_swap_xy ? columns_ : rows_;
  f.image.create(out_h, out_w, CV_8UC1);
  for (int y = 0; y < rows_; ++y)
    for (int x = 0; x < columns_; ++x) {
      int px = options_.aps_flip_x ? columns_ - 1 - x : x, py = options_.aps_flip_y ? rows_ - 1 - y : y;
      if (options_.aps_swap_xy) std::swap(px, py);
      f.image.at<std::uint8_t>(py, px) = static_cast<std::uint8_t>(pixels_[static_cast<std::size_t>(y * columns_ + x)] >> 8);
    }
  last_frame_t_ = f.t;
  out.frames.push_back(std::move(f));
  ++counts_.frames;
}

}  // namespace efio::davis
