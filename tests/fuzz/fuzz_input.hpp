#pragma once
// The fuzzers' input written to a scratch file of this process (the sources read files).
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace efio::fuzz {

// The process's scratch folder, removed when the fuzzer ends normally (a crash leaves it,
// with the input that crashed).
class ScratchDir {
 public:
  ScratchDir() : dir_(std::filesystem::temp_directory_path() / ("efio-fuzz-" + std::to_string(getpid()))) {
    std::filesystem::create_directories(dir_);
  }
  ~ScratchDir() {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

inline std::filesystem::path scratch(const std::string& name) {
  static const ScratchDir dir;
  return dir.path() / name;
}

inline void write(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

}  // namespace efio::fuzz
