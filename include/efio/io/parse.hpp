#pragma once
// Number parsing for text files: std::from_chars, plus an exact decimal-seconds parser so
// that "13.595874999000001" becomes 13 595 874 999 ns without a detour through double.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <system_error>

#include "efio/core/time.hpp"

namespace efio::io {

/// Parses a non-empty decimal number of seconds at the start of [first, last) into
/// nanoseconds, rounding half up at the ninth decimal; further digits are read and only used
/// for rounding. Accepts an exponent ("1.5e-3") through a double fallback.
/// Returns the end of the number, or nullptr when there is no number.
inline const char* parseSeconds(const char* first, const char* last, Timestamp& out) noexcept {
  const char* p = first;
  bool negative = false;
  if (p != last && (*p == '-' || *p == '+')) negative = (*p++ == '-');
  std::int64_t whole = 0;
  const char* digits_begin = p;
  while (p != last && static_cast<unsigned>(*p - '0') < 10u) {
    if (whole > (INT64_MAX / kNanosecondsPerSecond) / 10) return nullptr;  // overflow
    whole = whole * 10 + (*p++ - '0');
  }
  bool any_digit = p != digits_begin;
  std::int64_t frac = 0;
  int frac_digits = 0;
  bool round_up = false;
  if (p != last && *p == '.') {
    ++p;
    const char* frac_begin = p;
    while (p != last && static_cast<unsigned>(*p - '0') < 10u) {
      if (frac_digits < 9) {
        frac = frac * 10 + (*p - '0');
        ++frac_digits;
      } else if (frac_digits == 9) {
        round_up = *p >= '5';
        ++frac_digits;
      }
      ++p;
    }
    any_digit = any_digit || p != frac_begin;
  }
  if (!any_digit) return nullptr;
  if (p != last && (*p == 'e' || *p == 'E')) {  // rare: fall back to double
    double value = 0.0;
    const auto [end, ec] = std::from_chars(first, last, value);
    // Beyond ±9.2e9 s the nanoseconds do not fit in 64 bits.
    if (ec != std::errc() || !std::isfinite(value) || std::abs(value) > 9.2e9) return nullptr;
    out = secondsToNs(value);
    return end;
  }
  for (int i = frac_digits; i < 9; ++i) frac *= 10;
  const std::int64_t below_second = frac + (round_up ? 1 : 0);
  // The digit loop stops at ten digits; 9223372036.854775807 s is the last that fits.
  if (whole > (INT64_MAX - below_second) / kNanosecondsPerSecond) return nullptr;
  const std::int64_t ns = whole * kNanosecondsPerSecond + below_second;
  out = negative ? -ns : ns;
  return p;
}

/// Formats nanoseconds as seconds with exactly nine decimals.
inline std::string formatSeconds(Timestamp ns) {
  const bool negative = ns < 0;
  const std::uint64_t magnitude = negative ? static_cast<std::uint64_t>(-(ns + 1)) + 1u
                                           : static_cast<std::uint64_t>(ns);
  char buffer[32];
  const int n = std::snprintf(buffer, sizeof buffer, "%s%llu.%09llu", negative ? "-" : "",
                              static_cast<unsigned long long>(magnitude / 1'000'000'000u),
                              static_cast<unsigned long long>(magnitude % 1'000'000'000u));
  return std::string(buffer, static_cast<std::size_t>(n));
}

/// Skips spaces and tabs.
inline const char* skipBlanks(const char* p, const char* last) noexcept {
  while (p != last && (*p == ' ' || *p == '\t')) ++p;
  return p;
}

/// Parses a double with from_chars; returns nullptr on failure.
inline const char* parseDouble(const char* first, const char* last, double& out) noexcept {
  if (first != last && *first == '+') ++first;
  const auto [end, ec] = std::from_chars(first, last, out);
  return ec == std::errc() ? end : nullptr;
}

/// Splits a line into whitespace-separated fields of doubles. Returns the count parsed, or
/// -1 when a field is not a number or more than `max` fields are present.
inline int parseDoubles(std::string_view line, double* out, int max) noexcept {
  const char* p = line.data();
  const char* last = p + line.size();
  int n = 0;
  for (;;) {
    p = skipBlanks(p, last);
    if (p == last || *p == '\r' || *p == '\n') return n;
    if (n == max) return -1;
    const char* end = parseDouble(p, last, out[n]);
    if (!end || (end != last && *end != ' ' && *end != '\t' && *end != '\r' && *end != '\n')) return -1;
    ++n;
    p = end;
  }
}

}  // namespace efio::io
