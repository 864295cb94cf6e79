// libFuzzer: an ECD folder from any bytes, split at NUL bytes into events.txt, imu.txt,
// images.txt and groundtruth.txt (the line parsers, the stream checks, images.txt's
// references). Only an efio::Error may come out.
#include <array>

#include "efio/core/memory_source.hpp"
#include "efio/plugins/ecd/ecd_source.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto folder = efio::fuzz::scratch("ecd");
  static const std::array<const char*, 4> files = {"events.txt", "imu.txt", "images.txt", "groundtruth.txt"};
  std::filesystem::create_directories(folder);
  std::size_t begin = 0;
  for (std::size_t k = 0; k < files.size(); ++k) {
    std::size_t end = begin;
    while (end < size && data[end] != 0) ++end;
    if (begin <= size) efio::fuzz::write(folder / files[k], data + begin, std::min(end, size) - std::min(begin, size));
    begin = end + 1;
  }
  try {
    efio::ecd::EcdSource source(folder);
    efio::readAll(source);
  } catch (const efio::Error&) {
  }
  return 0;
}
