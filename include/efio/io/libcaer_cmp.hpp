#pragma once
// The compressed event packets of iniVation cameras in the ROS drivers
// (event_camera_msgs/EventPacket encoding `libcaer_cmp`, ros-event-camera/libcaer_driver):
// 16-bit little-endian words, the upper 4 bits a code:
//   0x0 TIME_HIGH    bits 12-23 of the µs since the packet's start (its time_base)
//   0x1 TIME_LOW     bits 0-11
//   0x2 ADDR_X       x (11 bits) of the events that follow
//   0x3 ADDR_Y       y (11 bits), polarity (bit 11): one event at (x, y)
//   0x4 VECT_BASE_Y  y (11 bits), polarity (bit 11) of the vector that follows
//   0x5 VECT_8       8-bit mask: events at (x, y + i) for its bits i; y then moves on by 8
// Times start from 0 in every packet; x, y and polarity carry from packet to packet. Events outside the sensor are
// skipped and counted; a word of another code (VECT_12 is named by the codec but never
// written) is an error.
#include <cstdint>
#include <span>
#include <string>

#include "efio/io/evt3.hpp"

namespace efio::io {

struct LibcaerCmpCounts {
  std::uint64_t words = 0;
  std::uint64_t cd_on = 0, cd_off = 0;
  std::uint64_t outside_sensor = 0;  ///< skipped
  std::uint64_t cd() const { return cd_on + cd_off; }
};

class LibcaerCmpDecoder {
 public:
  LibcaerCmpDecoder(int width, int height) : width_(width), height_(height) {}

  /// Decodes one packet of whole words (an odd length is the caller's error to report).
  /// Calls cd(dt_us, x, y, on) for every event inside the sensor, dt_us its µs since the
  /// packet's start.
  template <class Cd>
  void decode(std::span<const std::uint8_t> bytes, Cd&& cd, const std::string& where = {}) {
    std::uint64_t high = 0, low = 0;
    for (std::size_t i = 0; i + 1 < bytes.size(); i += 2) {
      const auto w = static_cast<std::uint16_t>(bytes[i] | (bytes[i + 1] << 8));
      const unsigned code = w >> 12;
      ++counts_.words;
      switch (code) {
        case 0x0: high = static_cast<std::uint64_t>(w & 0xFFFu) << 12; break;
        case 0x1: low = w & 0xFFFu; break;
        case 0x2: x_ = w & 0x7FFu; break;
        case 0x3: emit(cd, (high | low), x_, w & 0x7FFu, (w >> 11) & 1u); break;
        case 0x4:
          base_y_ = w & 0x7FFu;
          polarity_ = (w >> 11) & 1u;
          break;
        case 0x5:
          for (unsigned b = 0; b < 8; ++b)
            if ((w >> b) & 1u) emit(cd, (high | low), x_, base_y_ + b, polarity_);
          base_y_ += 8;
          break;
        default: throwUnknownWord(where, counts_.words - 1, code, "libcaer_cmp");
      }
    }
  }

  const LibcaerCmpCounts& counts() const { return counts_; }

 private:
  template <class Cd>
  void emit(Cd& cd, std::uint64_t t_us, unsigned x, unsigned y, unsigned on) {
    if (x >= static_cast<unsigned>(width_) || y >= static_cast<unsigned>(height_)) {
      ++counts_.outside_sensor;
      return;
    }
    ++(on ? counts_.cd_on : counts_.cd_off);
    cd(t_us, static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), on != 0);
  }

  int width_, height_;
  unsigned x_ = 0, base_y_ = 0, polarity_ = 0;
  LibcaerCmpCounts counts_;
};

}  // namespace efio::io
