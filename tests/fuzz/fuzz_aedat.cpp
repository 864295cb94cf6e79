// libFuzzer: any bytes as an AEDAT file (2.0, 3.1 or 4.0 by the first line). Only an
// efio::Error may come out.
#include "efio/core/memory_source.hpp"
#include "efio/plugins/aedat/aedat_source.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto path = efio::fuzz::scratch("input.aedat");
  efio::fuzz::write(path, data, size);
  try {
    efio::aedat::AedatSource source(path);
    efio::readAll(source);
  } catch (const efio::Error&) {
  }
  return 0;
}
