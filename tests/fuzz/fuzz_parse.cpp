// libFuzzer: the number parsers every text reader uses, on any line. They never read past
// the line, and a parsed time prints back to a number that parses to the same time.
#include <cstdlib>
#include <string>

#include "efio/io/parse.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string line(reinterpret_cast<const char*>(data), size);  // an exact-size copy: ASan sees overreads
  efio::Timestamp t = 0;
  const char* end = efio::io::parseSeconds(line.data(), line.data() + line.size(), t);
  if (end) {
    const std::string printed = efio::io::formatSeconds(t);
    efio::Timestamp again = 0;
    if (!efio::io::parseSeconds(printed.data(), printed.data() + printed.size(), again) || again != t) std::abort();
  }
  double values[8];
  efio::io::parseDoubles(line, values, 8);
  return 0;
}
