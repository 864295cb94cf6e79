#include <catch2/catch.hpp>

#include <cstdint>
#include <tuple>
#include <vector>

#include "efio/io/libcaer_cmp.hpp"
#include "../test_helpers.hpp"

using efio::io::LibcaerCmpDecoder;

namespace {

// libcaer_cmp words from the format's layout (code in the upper 4 bits).
std::uint16_t word(unsigned code, unsigned payload) { return static_cast<std::uint16_t>(code << 12 | (payload & 0xFFFu)); }
std::uint16_t timeHigh(std::uint64_t dt_us) { return word(0x0, static_cast<unsigned>(dt_us >> 12)); }
std::uint16_t timeLow(std::uint64_t dt_us) { return word(0x1, static_cast<unsigned>(dt_us)); }
std::uint16_t addrX(unsigned x) { return word(0x2, x); }
std::uint16_t addrY(unsigned y, bool on) { return word(0x3, y | (on ? 0x800u : 0u)); }
std::uint16_t vectBaseY(unsigned y, bool on) { return word(0x4, y | (on ? 0x800u : 0u)); }
std::uint16_t vect8(unsigned mask) { return word(0x5, mask); }

using Cd = std::vector<std::tuple<std::uint64_t, int, int, bool>>;

Cd decode(LibcaerCmpDecoder& d, const std::vector<std::uint16_t>& words) {
  Cd out;
  const auto bytes = efio::test::littleEndian(words);
  d.decode(bytes, [&](std::uint64_t t, std::uint16_t x, std::uint16_t y, bool on) { out.emplace_back(t, x, y, on); });
  return out;
}

}  // namespace

TEST_CASE("libcaer_cmp: every word, times per packet, positions carried across packets", "[libcaer_cmp]") {
  LibcaerCmpDecoder d(346, 260);
  const std::uint64_t t1 = 0x123456;  // µs since the packet's start: both halves of the time
  // ADDR_X then ADDR_Y: one event; VECT_BASE_Y then VECT_8: one per mask bit, y moving by 8
  // after each vector.
  CHECK(decode(d, {timeHigh(t1), timeLow(t1), addrX(300), addrY(17, true), vectBaseY(100, false), vect8(0b10000101),
                   vect8(0b1)}) == Cd{{t1, 300, 17, true}, {t1, 300, 100, false}, {t1, 300, 102, false},
                                      {t1, 300, 107, false}, {t1, 300, 108, false}});
  // The next packet's times start from 0 again; x carries over.
  CHECK(decode(d, {addrY(5, false), timeLow(9), addrY(6, true)}) == Cd{{0, 300, 5, false}, {9, 300, 6, true}});
  CHECK(d.counts().words == 10);
  CHECK(d.counts().cd_on == 2);
  CHECK(d.counts().cd_off == 5);
  // Outside the 346x260 sensor: skipped and counted.
  CHECK(decode(d, {addrX(346), addrY(0, true), addrX(0), vectBaseY(255, true), vect8(0xFF)}) ==
        Cd{{0, 0, 255, true}, {0, 0, 256, true}, {0, 0, 257, true}, {0, 0, 258, true}, {0, 0, 259, true}});
  CHECK(d.counts().outside_sensor == 4);
  // Codes 0x6-0xF are none of the format's.
  for (unsigned code = 0x6; code <= 0xF; ++code) {
    LibcaerCmpDecoder fresh(346, 260);
    const auto bytes = efio::test::littleEndian({timeLow(1), word(code, 0)});
    CHECK_THROWS_WITH(fresh.decode(bytes, [](std::uint64_t, std::uint16_t, std::uint16_t, bool) {}, "bag: message 3"),
                      std::string("bag: message 3: word 1: type 0x") + "0123456789ABCDEF"[code] +
                          " is not a libcaer_cmp word (is the data libcaer_cmp?)");
  }
}
