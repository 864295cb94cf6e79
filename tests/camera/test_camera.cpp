#include <catch2/catch.hpp>

#include "efio/camera/bearing_table.hpp"
#include "efio/camera/camera.hpp"
#include "efio/camera/davis_ijrr17.hpp"
#include "efio/camera/rig.hpp"
#include "../test_helpers.hpp"

using efio::camera::Camera;
using efio::camera::davisIjrr17;
using efio::camera::Distortion;
using efio::camera::DistortionType;

namespace {

// A fisheye lens (equidistant coefficients of a typical 180° lens).
Camera fisheye() {
  Distortion d;
  d.type = DistortionType::Equidistant;
  d.k = {-0.0131, 0.0171, -0.0131, 0.0031, 0.0};
  return Camera(640, 480, 280.0, 281.0, 318.0, 243.0, d);
}

double roundTripError(const Camera& cam, double u, double v) {
  const Eigen::Vector3d ray = cam.backProject({u, v});
  const auto px = cam.project(2.7 * ray);  // any depth
  REQUIRE(px);
  return (*px - Eigen::Vector2d(u, v)).norm();
}

void checkProjectionJacobian(const Camera& cam) {
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d px(efio::test::uniform(0, cam.width() - 1), efio::test::uniform(0, cam.height() - 1));
    const Eigen::Vector3d p = efio::test::uniform(0.3, 5.0) * cam.backProject(px);
    Eigen::Matrix<double, 2, 3> J = Eigen::Matrix<double, 2, 3>::Zero();
    REQUIRE(cam.project(p, &J));
    Eigen::Matrix<double, 2, 3> J_num;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d d = h * Eigen::Vector3d::Unit(k);
      J_num.col(k) = (*cam.project(p + d) - *cam.project(p - d)) / (2 * h);
    }
    INFO("pixel " << px.transpose() << " point " << p.transpose());
    CHECK((J - J_num).cwiseAbs().maxCoeff() < 1e-5 * std::max(1.0, J.cwiseAbs().maxCoeff()));
  }
}

}  // namespace

TEST_CASE("radtan project(backProject(px)) round trip below 1e-6 px over the whole DAVIS image", "[camera]") {
  const Camera cam = davisIjrr17();
  double worst = 0.0;
  for (int v = 0; v < cam.height(); ++v)
    for (int u = 0; u < cam.width(); ++u) worst = std::max(worst, roundTripError(cam, u + 0.25, v + 0.75));
  INFO("worst round-trip error " << worst << " px");
  CHECK(worst < 1e-6);
}

TEST_CASE("equidistant project(backProject(px)) round trip below 1e-6 px", "[camera]") {
  const Camera cam = fisheye();
  double worst = 0.0;
  for (int v = 0; v < cam.height(); v += 3)
    for (int u = 0; u < cam.width(); u += 3) worst = std::max(worst, roundTripError(cam, u + 0.5, v + 0.5));
  INFO("worst round-trip error " << worst << " px");
  CHECK(worst < 1e-6);
}

TEST_CASE("projection Jacobians match central differences", "[camera][jacobian]") {
  SECTION("radtan") { checkProjectionJacobian(davisIjrr17()); }
  SECTION("equidistant") { checkProjectionJacobian(fisheye()); }
  SECTION("radtan with k3") {
    Distortion d;
    d.type = DistortionType::RadTan;
    d.k = {-0.3, 0.1, 0.001, -0.002, 0.05};
    checkProjectionJacobian(Camera(240, 180, 200, 200, 120, 90, d));
  }
  SECTION("no distortion") { checkProjectionJacobian(Camera(240, 180, 200, 201, 120, 90)); }
}

TEST_CASE("pinhole projection without distortion is the closed form", "[camera]") {
  const Camera cam(240, 180, 200.0, 210.0, 120.0, 90.0);
  const auto px = cam.project({0.5, -0.25, 2.0});
  REQUIRE(px);
  CHECK(px->x() == Approx(120.0 + 200.0 * 0.25));
  CHECK(px->y() == Approx(90.0 - 210.0 * 0.125));
  CHECK_FALSE(cam.project({0.0, 0.0, -1.0}));
  CHECK_FALSE(cam.project({1.0, 0.0, 0.0}));
}

TEST_CASE("radtan distortion matches the OpenCV model at a hand-computed point", "[camera]") {
  Distortion d;
  d.type = DistortionType::RadTan;
  d.k = {0.1, 0.01, 0.001, 0.002, 0.0};
  const Eigen::Vector2d x(0.2, -0.1);
  const double r2 = 0.05, radial = 1 + 0.1 * r2 + 0.01 * r2 * r2;
  const Eigen::Vector2d expected(0.2 * radial + 2 * 0.001 * 0.2 * -0.1 + 0.002 * (r2 + 2 * 0.04),
                                 -0.1 * radial + 0.001 * (r2 + 2 * 0.01) + 2 * 0.002 * 0.2 * -0.1);
  CHECK((d.apply(x) - expected).norm() < 1e-15);
}

TEST_CASE("bearing table holds the undistorted bearing of every pixel", "[camera]") {
  const Camera cam = davisIjrr17();
  const efio::camera::BearingTable table(cam);
  for (int v = 0; v < cam.height(); v += 17)
    for (int u = 0; u < cam.width(); u += 13) {
      const Eigen::Vector3d b = cam.backProject(Eigen::Vector2d(u, v));
      const auto i = table.index(u, v);
      CHECK(table.bx()[i] == Approx(b.x()).margin(1e-6));
      CHECK(table.by()[i] == Approx(b.y()).margin(1e-6));
    }
}

TEST_CASE("a single-camera rig serves both sensor roles", "[camera]") {
  efio::camera::Rig rig;
  CHECK_THROWS_AS(rig.camera(efio::camera::kEventCamera), efio::ConfigError);
  rig.cameras.push_back({"dvs", davisIjrr17(), efio::SE3()});
  CHECK(&rig.camera(efio::camera::kStandardCamera) == &rig.cameras[0]);
}
