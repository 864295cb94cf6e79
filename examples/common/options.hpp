#pragma once
// Parsing the programs' command-line values.
#include <charconv>
#include <string>
#include <string_view>
#include <system_error>

#include "efio/core/error.hpp"

namespace efio::examples {

/// Whether all of `text` is a number, read into `out` ("8x" is refused, not read as 8).
template <class T>
bool wholeNumber(std::string_view text, T& out) {
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
  return ec == std::errc() && end == text.data() + text.size();
}

/// A number option's value, all of it a number (else: "--start takes a number, not '5s'").
template <class T>
T number(const std::string& option, const std::string& text) {
  T v{};
  if (!wholeNumber(text, v)) throw ConfigError(option + " takes a number, not '" + text + "'");
  return v;
}

}  // namespace efio::examples
