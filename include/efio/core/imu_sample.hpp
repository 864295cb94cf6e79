#pragma once
#include <Eigen/Core>

#include "efio/core/time.hpp"

namespace efio {

/// One IMU reading in the IMU (body) frame B: specific force (m/s^2, includes the reaction
/// to gravity, so +9.81 along the up axis at rest) and angular rate (rad/s).
struct ImuSample {
  Timestamp t = 0;
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();

  friend bool operator==(const ImuSample&, const ImuSample&) = default;
};

}  // namespace efio
