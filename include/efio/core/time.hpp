#pragma once
// Time inside efio is an integer count of nanoseconds. Seconds appear only at file
// boundaries, through the conversions below.
#include <cmath>
#include <cstdint>

namespace efio {

/// Nanoseconds since an arbitrary epoch (the sensor's or the file's).
using Timestamp = std::int64_t;
/// A signed duration in nanoseconds.
using Duration = std::int64_t;

inline constexpr Duration kNanosecondsPerSecond = 1'000'000'000;

/// Seconds to nanoseconds, rounded to the nearest nanosecond (file boundary only).
inline Timestamp secondsToNs(double seconds) noexcept {
  return static_cast<Timestamp>(std::llround(seconds * 1e9));
}
/// Nanoseconds to seconds (file boundary and reporting only).
constexpr double nsToSeconds(Duration ns) noexcept { return static_cast<double>(ns) * 1e-9; }

constexpr Duration milliseconds(std::int64_t ms) noexcept { return ms * 1'000'000; }
constexpr Duration microseconds(std::int64_t us) noexcept { return us * 1'000; }

}  // namespace efio
