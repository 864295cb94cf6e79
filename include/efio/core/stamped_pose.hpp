#pragma once
#include <vector>

#include "efio/core/se3.hpp"
#include "efio/core/time.hpp"

namespace efio {

/// A pose with its timestamp: T_W_X of whatever frame X the context names.
struct StampedPose {
  Timestamp t = 0;
  SE3 pose;
};
using Trajectory = std::vector<StampedPose>;

}  // namespace efio
