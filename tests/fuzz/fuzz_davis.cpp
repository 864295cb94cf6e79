// libFuzzer: any bytes as a DAVIS USB stream, fed in chunks whose size the first byte sets.
// The decoder never throws; what it emits must keep the stream contract (inside the sensor,
// each stream in time order, finite IMU values), or the fuzzer stops.
#include <cstdlib>

#include "efio/plugins/davis/decoder.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  efio::davis::DecoderOptions o;
  o.chip = (data[0] & 1) ? efio::davis::Chip::Davis346 : efio::davis::Chip::Davis240;
  o.dvs_swap_xy = data[0] & 2;
  o.aps_flip_x = data[0] & 4;
  const std::size_t chunk = 1 + (data[0] >> 3);
  efio::davis::DavisDecoder d(o);
  efio::Batch b;
  for (std::size_t at = 1; at < size; at += chunk) d.feed(std::span(data + at, std::min(chunk, size - at)), b);
  for (std::size_t i = 0; i < b.events.size(); ++i)
    if (b.events[i].x >= d.width() || b.events[i].y >= d.height() || (i > 0 && b.events[i].t < b.events[i - 1].t)) std::abort();
  for (std::size_t i = 0; i < b.imu.size(); ++i)
    if (!b.imu[i].acc.allFinite() || !b.imu[i].gyro.allFinite() || (i > 0 && b.imu[i].t <= b.imu[i - 1].t)) std::abort();
  for (std::size_t i = 1; i < b.frames.size(); ++i)
    if (b.frames[i].t <= b.frames[i - 1].t) std::abort();
  return 0;
}
