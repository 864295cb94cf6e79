#pragma once
#include <cstdint>
#include <vector>

#include "efio/core/time.hpp"

namespace efio {

/// One polarity event: a brightness change of the pixel (x, y) at time t.
struct Event {
  Timestamp t = 0;
  std::uint16_t x = 0;
  std::uint16_t y = 0;
  bool polarity = false;  ///< true: brightness increased (ON)

  friend bool operator==(const Event&, const Event&) = default;
};

/// Events in time order, contiguous in memory.
using EventArray = std::vector<Event>;

}  // namespace efio
