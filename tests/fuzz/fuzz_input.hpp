#pragma once
// The fuzzers' input written to a scratch file of this process (the sources read files).
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace efio::fuzz {

inline std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("efio-fuzz-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

inline void write(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

}  // namespace efio::fuzz
