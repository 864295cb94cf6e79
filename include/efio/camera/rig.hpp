#pragma once
// The sensor rig: cameras with their extrinsics, the camera–IMU time offset and the IMU
// noise model. Every calibration reader in efio/io produces one of these.
#include <string>
#include <vector>

#include "efio/camera/camera.hpp"
#include "efio/core/se3.hpp"
#include "efio/core/time.hpp"

namespace efio::camera {

/// Continuous-time IMU noise (Kalibr's convention and units).
struct ImuNoise {
  double gyro_noise_density = 12.0e-4;  ///< rad/s/√Hz
  double gyro_random_walk = 0.03;       ///< rad/s²/√Hz
  double acc_noise_density = 8.0e-3;    ///< m/s²/√Hz
  double acc_random_walk = 0.1;         ///< m/s³/√Hz
  double rate_hz = 1000.0;              ///< nominal sample rate
};

/// One camera of the rig and its pose in the body (IMU) frame B.
struct CameraSensor {
  std::string label;
  Camera camera;
  SE3 T_B_C;
};

/// Index of each camera role in Rig::cameras when both are present (the paper's sensor
/// numbering: 0 = event camera, 1 = standard camera). A DAVIS has one pixel array for both.
inline constexpr std::size_t kEventCamera = 0;
inline constexpr std::size_t kStandardCamera = 1;

struct Rig {
  std::string label;
  std::vector<CameraSensor> cameras;
  /// Kalibr's timeshift_cam_imu: t_imu = t_cam + time_offset_cam_imu. Positive when the IMU
  /// clock lags the camera (the ECD's DAVIS: +2.4 ms).
  Duration time_offset_cam_imu = 0;
  ImuNoise imu;
  /// What the reader had to assume (e.g. identity extrinsics); callers print these once.
  std::vector<std::string> warnings;

  /// The camera used for a role; a single-camera rig serves both roles.
  const CameraSensor& camera(std::size_t role) const {
    if (cameras.empty()) throw ConfigError("Rig '" + label + "' has no camera");
    return cameras.size() > role ? cameras[role] : cameras.front();
  }
};

}  // namespace efio::camera
