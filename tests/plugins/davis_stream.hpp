#pragma once
// Builds DAVIS byte streams word by word, as the device sends them (see
// ../shared/reference/davis-usb-protocol.md), for the decoder's tests and test captures.
#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

namespace efio::test {

class DavisStream {
 public:
  std::vector<std::uint8_t> bytes;

  void word(std::uint16_t w) {
    bytes.push_back(static_cast<std::uint8_t>(w & 0xFF));
    bytes.push_back(static_cast<std::uint8_t>(w >> 8));
  }
  void special(std::uint16_t code) { word(code); }
  void misc8(int sub, int byte) { word(static_cast<std::uint16_t>(0x5000 | (sub << 8) | (byte & 0xFF))); }

  /// Advances the device clock to `us` (µs since the last reset) with wrap and timestamp words.
  void time(std::uint64_t us) {
    const std::uint64_t base = us - us % 0x8000;
    while (wrap_ < base) {
      const std::uint64_t n = std::min<std::uint64_t>(4095, (base - wrap_) / 0x8000);
      word(static_cast<std::uint16_t>(0x7000 | n));
      wrap_ += n * 0x8000;
    }
    word(static_cast<std::uint16_t>(0x8000 | (us % 0x8000)));
  }
  void reset() {
    special(1);
    wrap_ = 0;
  }

  void row(int y) { word(static_cast<std::uint16_t>(0x1000 | y)); }
  void column(int x, bool on) { word(static_cast<std::uint16_t>((on ? 0x3000 : 0x2000) | x)); }
  void event(std::uint64_t us, int x, int y, bool on) {
    time(us);
    row(y);
    column(x, on);
  }

  /// One IMU sample (raw MPU values), ending at `us`.
  void imu(std::uint64_t us, std::array<std::int16_t, 3> acc, std::int16_t temp, std::array<std::int16_t, 3> gyro,
           int accel_code = 1, int gyro_code = 1, int bytes_to_send = 14) {
    time(us);
    special(5);
    misc8(3, (7 << 5) | (accel_code << 2) | gyro_code);
    std::vector<std::int16_t> v{acc[0], acc[1], acc[2], temp, gyro[0], gyro[1], gyro[2]};
    int sent = 0;
    for (std::int16_t x : v)
      for (int b : {(x >> 8) & 0xFF, x & 0xFF})
        if (sent++ < bytes_to_send) misc8(0, b);
    special(7);
  }

  /// One APS frame of `columns` x `rows`, read column by column: reset reads, then signal
  /// reads (values given per pixel), exposure from `exposure_start` to `exposure_end` µs.
  void frame(std::uint64_t start_us, std::uint64_t exposure_start, std::uint64_t exposure_end, int columns, int rows,
             const std::function<int(int x, int y)>& reset, const std::function<int(int x, int y)>& signal,
             int reset_columns = -1) {
    time(start_us);
    special(8);
    for (int x = 0; x < (reset_columns < 0 ? columns : reset_columns); ++x) {
      special(11);
      for (int y = 0; y < rows; ++y) adc(reset(x, y));
      special(13);
    }
    time(exposure_start);
    special(14);
    time(exposure_end);
    special(15);
    for (int x = 0; x < columns; ++x) {
      special(12);
      for (int y = 0; y < rows; ++y) adc(signal(x, y));
      special(13);
    }
    special(10);
  }
  void adc(int v) { word(static_cast<std::uint16_t>(0x4000 | (v & 0x3FF))); }

 private:
  std::uint64_t wrap_ = 0;
};

}  // namespace efio::test
