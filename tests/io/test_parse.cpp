#include <catch2/catch.hpp>

#include <cstdint>
#include <cstring>

#include "efio/io/parse.hpp"

using efio::Timestamp;

namespace {
Timestamp seconds(const char* text) {
  Timestamp t = -12345;
  const char* end = efio::io::parseSeconds(text, text + std::strlen(text), t);
  REQUIRE(end == text + std::strlen(text));
  return t;
}
}  // namespace

TEST_CASE("decimal seconds parse exactly to nanoseconds", "[parse]") {
  CHECK(seconds("0") == 0);
  CHECK(seconds("1.5") == 1'500'000'000);
  CHECK(seconds("0.000000001") == 1);
  CHECK(seconds("1403636580.013555527") == 1'403'636'580'013'555'527);
  CHECK(seconds("13.595874999000001") == 13'595'874'999);  // ECD excerpts print 17 digits
  CHECK(seconds("13.5958749995") == 13'595'875'000);       // rounds at the ninth decimal
  CHECK(seconds(".25") == 250'000'000);
  CHECK(seconds("-0.5") == -500'000'000);
  CHECK(seconds("1.5e-3") == 1'500'000);
  CHECK(seconds("9223372036.854775807") == INT64_MAX);  // the last time 64-bit ns hold
  CHECK(seconds("-9223372036.854775807") == -INT64_MAX);
}

TEST_CASE("non-numbers are rejected", "[parse]") {
  Timestamp t = 0;
  // The last six do not fit in 64-bit ns (fuzz_parse found a line like "9223372037.").
  for (const char* bad : {"", "abc", ".", "-", "nan", "1e300", "-2e10", "9223372037.", "9223372036.854775808",
                          "0009999999999", "99999999999"}) {
    INFO(bad);
    CHECK(efio::io::parseSeconds(bad, bad + std::strlen(bad), t) == nullptr);
  }
}

TEST_CASE("seconds format with nine decimals and round-trip", "[parse]") {
  CHECK(efio::io::formatSeconds(1'403'636'580'013'555'527) == "1403636580.013555527");
  CHECK(efio::io::formatSeconds(5) == "0.000000005");
  CHECK(efio::io::formatSeconds(-1'500'000'000) == "-1.500000000");
  for (Timestamp t : {Timestamp{0}, Timestamp{999'999'999}, Timestamp{123'456'789'012}}) {
    const std::string s = efio::io::formatSeconds(t);
    CHECK(seconds(s.c_str()) == t);
  }
}

TEST_CASE("parseDoubles splits a line into numbers", "[parse]") {
  double v[4];
  CHECK(efio::io::parseDoubles("1 2.5\t-3e2  \r", v, 4) == 3);
  CHECK(v[2] == -300.0);
  CHECK(efio::io::parseDoubles("1 x 3", v, 4) == -1);
  CHECK(efio::io::parseDoubles("1 2 3 4 5", v, 4) == -1);
  CHECK(efio::io::parseDoubles("1 2,3", v, 4) == -1);
  CHECK(efio::io::parseDoubles("", v, 4) == 0);
}
