#pragma once
// Parsers for the lines of the ECD text files. The event parser is the hot one (10^8 lines
// per sequence): no allocation, no exceptions, no locale; errors come back as a code that
// the caller turns into a message with the file and line.
#include <cstdint>
#include <string>
#include <string_view>

#include "efio/core/event.hpp"
#include "efio/core/imu_sample.hpp"
#include "efio/io/parse.hpp"

namespace efio::ecd {

enum class LineError {
  None,
  Blank,          ///< empty or comment line (not an error for the caller to report)
  Columns,        ///< wrong number of columns
  NotANumber,     ///< a field is not a number
  NonFinite,      ///< NaN or infinity
  OutOfSensor,    ///< x or y outside the sensor
  BadPolarity,    ///< polarity other than 0 or 1
};

namespace detail {
inline bool isBlank(char c) { return c == ' ' || c == '\t'; }

// Reads an optionally negative integer (saturating far beyond any sensor size); nullptr
// when the field is not an integer.
inline const char* parseInteger(const char* p, const char* last, std::int64_t& v) {
  const bool negative = p != last && *p == '-';
  if (negative) ++p;
  const char* start = p;
  std::int64_t x = 0;
  while (p != last && static_cast<unsigned>(*p - '0') < 10u) {
    x = x < (std::int64_t{1} << 40) ? x * 10 + (*p - '0') : x;
    ++p;
  }
  if (p == start || (p != last && !isBlank(*p))) return nullptr;
  v = negative ? -x : x;
  return p;
}
}  // namespace detail

/// True for lines to skip: empty, blank or starting with '#'.
inline bool isSkippable(std::string_view line) {
  const char* p = io::skipBlanks(line.data(), line.data() + line.size());
  return p == line.data() + line.size() || *p == '#';
}

/// `t x y p` (t in seconds, p 0 or 1). Checks the columns, the numbers, the sensor bounds
/// (width × height) and the polarity.
inline LineError parseEventLine(std::string_view line, int width, int height, Event& e) {
  const char* p = line.data();
  const char* last = p + line.size();
  p = io::skipBlanks(p, last);
  if (p == last || *p == '#') return LineError::Blank;
  const char* q = io::parseSeconds(p, last, e.t);
  if (!q) return LineError::NotANumber;
  if (q != last && !detail::isBlank(*q)) return LineError::NotANumber;
  std::int64_t v[3];
  for (int i = 0; i < 3; ++i) {
    q = io::skipBlanks(q, last);
    if (q == last) return LineError::Columns;
    q = detail::parseInteger(q, last, v[i]);
    if (!q) return LineError::NotANumber;
  }
  if (io::skipBlanks(q, last) != last) return LineError::Columns;
  if (v[0] < 0 || v[0] >= width || v[1] < 0 || v[1] >= height) return LineError::OutOfSensor;
  if (v[2] != 0 && v[2] != 1) return LineError::BadPolarity;
  e.x = static_cast<std::uint16_t>(v[0]);
  e.y = static_cast<std::uint16_t>(v[1]);
  e.polarity = v[2] == 1;
  return LineError::None;
}

/// The common event line `S.FFFFFFFFF X Y P\n` (single spaces, no sign, integers of at
/// most 5 digits inside the sensor, polarity 0 or 1), parsed where it lies in a buffer,
/// without first finding its end: returns the bytes it used, its '\n' included, or 0 when
/// the buffer does not start with such a complete line (a comment, a blank, tabs, '\r',
/// an error, the buffer's end). The caller then takes that line whole to parseEventLine,
/// which accepts every line this one does and gives the same event: the time is read by
/// the same function, and integers that short cannot differ.
inline std::size_t parseEventInBuffer(std::string_view buffer, int width, int height, Event& e) {
  const char* const first = buffer.data();
  const char* const last = first + buffer.size();
  if (first == last || static_cast<unsigned>(*first - '0') >= 10u) return 0;
  const char* q = io::parseSeconds(first, last, e.t);
  int v[3];
  for (int i = 0; i < 3; ++i) {
    if (!q || q == last || *q != ' ') return 0;
    const char* start = ++q;
    int x = 0;
    while (q != last && q - start < 5 && static_cast<unsigned>(*q - '0') < 10u) x = x * 10 + (*q++ - '0');
    if (q == start) return 0;
    v[i] = x;
  }
  if (q == last || *q != '\n' || v[0] >= width || v[1] >= height || v[2] > 1) return 0;
  e.x = static_cast<std::uint16_t>(v[0]);
  e.y = static_cast<std::uint16_t>(v[1]);
  e.polarity = v[2] == 1;
  return static_cast<std::size_t>(q + 1 - first);
}

/// `t ax ay az gx gy gz` (seconds, m/s², rad/s).
inline LineError parseImuLine(std::string_view line, ImuSample& s) {
  const char* p = io::skipBlanks(line.data(), line.data() + line.size());
  const char* last = line.data() + line.size();
  if (p == last || *p == '#') return LineError::Blank;
  const char* q = io::parseSeconds(p, last, s.t);
  if (!q || (q != last && !detail::isBlank(*q))) return LineError::NotANumber;
  double v[6];
  const int n = io::parseDoubles(std::string_view(q, static_cast<std::size_t>(last - q)), v, 6);
  if (n < 0) {
    // distinguish too many columns from a bad number
    double probe[8];
    return io::parseDoubles(std::string_view(q, static_cast<std::size_t>(last - q)), probe, 8) > 6 ? LineError::Columns
                                                                                                  : LineError::NotANumber;
  }
  if (n != 6) return LineError::Columns;
  for (double x : v)
    if (!std::isfinite(x)) return LineError::NonFinite;
  s.acc = Eigen::Vector3d(v[0], v[1], v[2]);
  s.gyro = Eigen::Vector3d(v[3], v[4], v[5]);
  return LineError::None;
}

/// `t images/frame_XXXXXXXX.png`: the timestamp and the relative image path.
inline LineError parseImageLine(std::string_view line, Timestamp& t, std::string_view& image) {
  const char* p = io::skipBlanks(line.data(), line.data() + line.size());
  const char* last = line.data() + line.size();
  if (p == last || *p == '#') return LineError::Blank;
  const char* q = io::parseSeconds(p, last, t);
  if (!q || (q != last && !detail::isBlank(*q))) return LineError::NotANumber;
  q = io::skipBlanks(q, last);
  const char* end = q;
  while (end != last && !detail::isBlank(*end)) ++end;
  if (end == q || io::skipBlanks(end, last) != last) return LineError::Columns;
  image = std::string_view(q, static_cast<std::size_t>(end - q));
  return LineError::None;
}

}  // namespace efio::ecd
