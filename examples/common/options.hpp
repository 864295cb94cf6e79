#pragma once
// Parsing the programs' command-line values.
#include <charconv>
#include <string>
#include <system_error>

#include "efio/core/error.hpp"

namespace efio::examples {

/// A number option's value, all of it a number (else: "--start takes a number, not '5s'").
template <class T>
T number(const std::string& option, const std::string& text) {
  T v{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size()) throw ConfigError(option + " takes a number, not '" + text + "'");
  return v;
}

}  // namespace efio::examples
