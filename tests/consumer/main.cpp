// Uses the installed umbrella header: a camera projects a point and a pose composes.
#include <efio/efio.hpp>

#include <cstdio>

int main() {
  const efio::camera::Camera cam(240, 180, 200.0, 200.0, 120.0, 90.0);
  const efio::SE3 T_C_W(efio::SO3::exp(Eigen::Vector3d(0.0, 0.1, 0.0)), Eigen::Vector3d(0.0, 0.0, 1.0));
  const auto px = cam.project(T_C_W * Eigen::Vector3d(0.0, 0.0, 1.0));
  if (!px) return 1;
  std::printf("pixel %.3f %.3f\n", px->x(), px->y());
  return 0;
}
