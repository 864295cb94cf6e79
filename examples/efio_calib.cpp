// efio_calib: reads a calibration in any supported format (Kalibr camchain-imucam.yaml,
// ze rig YAML, ECD calib.txt), validates it and prints the rig as efio understands it.
//   efio_calib CALIB [--imu IMU.yaml]
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>

#include "efio/camera/rig.hpp"
#include "efio/core/error.hpp"
#include "efio/io/calibration.hpp"

namespace {

void printRig(const efio::camera::Rig& rig) {
  std::printf("rig '%s': %zu camera(s), time offset cam->imu %+.6f s\n", rig.label.c_str(), rig.cameras.size(),
              efio::nsToSeconds(rig.time_offset_cam_imu));
  for (const auto& s : rig.cameras) {
    const auto& c = s.camera;
    const auto& k = c.distortion().k;
    std::printf("  %-10s %dx%d  fx %.4f fy %.4f cx %.4f cy %.4f  %s [%.6g %.6g %.6g %.6g %.6g]\n", s.label.c_str(),
                c.width(), c.height(), c.fx(), c.fy(), c.cx(), c.cy(), efio::camera::toString(c.distortion().type).c_str(),
                k[0], k[1], k[2], k[3], k[4]);
    const Eigen::Vector3d t = s.T_B_C.translation();
    const Eigen::Vector3d r = s.T_B_C.so3().log();
    std::printf("             T_B_C: t = [%.5f %.5f %.5f] m, rotation %.3f deg\n", t.x(), t.y(), t.z(),
                r.norm() * 180.0 / M_PI);
    // Worst undistortion round trip over the image border: a quick sanity check of the model.
    double worst = 0.0;
    for (int u = 0; u < c.width(); ++u)
      for (int v : {0, c.height() - 1}) {
        const auto px = c.project(c.backProject(Eigen::Vector2d(u, v)));
        worst = px ? std::max(worst, (*px - Eigen::Vector2d(u, v)).norm()) : 1e9;
      }
    std::printf("             border round-trip error %.2e px\n", worst);
  }
  const auto& n = rig.imu;
  std::printf("  imu        %.0f Hz  gyro noise %.3g rad/s/sqrt(Hz), walk %.3g; acc noise %.3g m/s^2/sqrt(Hz), walk %.3g\n",
              n.rate_hz, n.gyro_noise_density, n.gyro_random_walk, n.acc_noise_density, n.acc_random_walk);
  for (const auto& w : rig.warnings) std::printf("warning: %s\n", w.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  std::optional<std::string> calib, imu;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--imu" && i + 1 < argc) {
      imu = argv[++i];
    } else if (arg == "-h" || arg == "--help") {
      std::puts("usage: efio_calib CALIB [--imu IMU.yaml]\n"
                "  CALIB: Kalibr camchain-imucam.yaml, ze rig YAML or ECD calib.txt");
      return 0;
    } else if (!calib && arg.rfind("--", 0) != 0) {
      calib = arg;
    } else {
      std::cerr << "efio_calib: unknown argument '" << arg << "' (see --help)\n";
      return 2;
    }
  }
  if (!calib) {
    std::cerr << "efio_calib: no calibration file given (see --help)\n";
    return 2;
  }
  try {
    printRig(efio::io::readRig(*calib, imu));
  } catch (const efio::Error& e) {
    std::cerr << "efio_calib: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
