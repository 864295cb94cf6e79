#include <catch2/catch.hpp>

#include <cmath>

#include "efio/core/se3.hpp"
#include "efio/core/so3.hpp"
#include "../test_helpers.hpp"

using efio::SE3;
using efio::SO3;
using efio::Vector6d;
using efio::test::randomVector;

namespace {

double rotationDistance(const SO3& a, const SO3& b) { return (a.inverse() * b).log().norm(); }

// Tangent vectors covering identity, near identity, random and near θ = π.
std::vector<Eigen::Vector3d> testRotationVectors() {
  std::vector<Eigen::Vector3d> out = {Eigen::Vector3d::Zero(), Eigen::Vector3d(1e-10, 0, 0),
                                      Eigen::Vector3d(1e-7, -2e-7, 3e-8), Eigen::Vector3d(0, 0, 1e-5)};
  for (int i = 0; i < 50; ++i) {
    Eigen::Vector3d w = randomVector();
    if (w.norm() > M_PI - 0.05) w *= (M_PI - 0.05) / w.norm();
    out.push_back(w);
  }
  for (int i = 0; i < 10; ++i) out.push_back(randomVector().normalized() * (M_PI - 1e-6 * (i + 1)));
  return out;
}

}  // namespace

TEST_CASE("SO3 exp and log are inverse near identity, at random and near pi", "[lie]") {
  for (const auto& w : testRotationVectors()) {
    const Eigen::Vector3d back = SO3::exp(w).log();
    CHECK((back - w).norm() < 1e-9 * std::max(1.0, w.norm()));
  }
}

TEST_CASE("SO3 log at exactly pi returns an angle of pi", "[lie]") {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
  const Eigen::Vector3d w = SO3::exp(M_PI * axis).log();
  CHECK(w.norm() == Approx(M_PI).margin(1e-12));
  CHECK(std::abs(w.normalized().dot(axis)) == Approx(1.0).margin(1e-12));
}

TEST_CASE("SO3 exp matches the Rodrigues formula and composes", "[lie]") {
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d w = randomVector();
    const double theta = w.norm();
    const Eigen::Matrix3d K = efio::hat(w / theta);
    const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() + std::sin(theta) * K + (1 - std::cos(theta)) * K * K;
    CHECK((SO3::exp(w).matrix() - R).cwiseAbs().maxCoeff() < 1e-12);
    const SO3 a = SO3::exp(w), b = SO3::exp(randomVector());
    CHECK(((a * b).matrix() - a.matrix() * b.matrix()).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(rotationDistance(a * a.inverse(), SO3()) < 1e-12);
  }
}

TEST_CASE("hat and vee are inverse and hat is the cross product", "[lie]") {
  const Eigen::Vector3d w = randomVector(), v = randomVector();
  CHECK((efio::vee(efio::hat(w)) - w).norm() == 0.0);
  CHECK((efio::hat(w) * v - w.cross(v)).norm() < 1e-14);
}

TEST_CASE("SO3 right and left Jacobians match central differences", "[lie][jacobian]") {
  const double h = 1e-6;
  for (const auto& w : testRotationVectors()) {
    if (w.norm() > 3.0) continue;  // the inverse Jacobian is singular at 2π; stay well inside
    Eigen::Matrix3d Jr_num, Jl_num;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d d = h * Eigen::Vector3d::Unit(k);
      // Jr: Log(Exp(w)^-1 Exp(w + d)) / h ; Jl: Log(Exp(w + d) Exp(w)^-1) / h
      Jr_num.col(k) = ((SO3::exp(w).inverse() * SO3::exp(w + d)).log() -
                       (SO3::exp(w).inverse() * SO3::exp(w - d)).log()) / (2 * h);
      Jl_num.col(k) = ((SO3::exp(w + d) * SO3::exp(w).inverse()).log() -
                       (SO3::exp(w - d) * SO3::exp(w).inverse()).log()) / (2 * h);
    }
    CHECK((efio::rightJacobian(w) - Jr_num).cwiseAbs().maxCoeff() < 1e-7);
    CHECK((efio::leftJacobian(w) - Jl_num).cwiseAbs().maxCoeff() < 1e-7);
    CHECK((efio::rightJacobian(w) * efio::rightJacobianInverse(w) - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-9);
    CHECK((efio::leftJacobian(w) * efio::leftJacobianInverse(w) - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-9);
  }
}

TEST_CASE("SE3 exp and log are inverse and exp matches the matrix exponential", "[lie]") {
  for (const auto& w : testRotationVectors()) {
    Vector6d xi;
    xi << randomVector(2.0), w;
    const SE3 T = SE3::exp(xi);
    CHECK((T.log() - xi).norm() < 1e-8 * std::max(1.0, xi.norm()));
    // Matrix exponential of the twist by scaling and squaring of its Taylor series.
    Eigen::Matrix4d X = Eigen::Matrix4d::Zero();
    X.topLeftCorner<3, 3>() = efio::hat(w);
    X.topRightCorner<3, 1>() = xi.head<3>();
    const int squarings = 10;
    const Eigen::Matrix4d Y = X / std::pow(2.0, squarings);
    Eigen::Matrix4d E = Eigen::Matrix4d::Identity(), term = Eigen::Matrix4d::Identity();
    for (int k = 1; k < 12; ++k) {
      term = term * Y / k;
      E += term;
    }
    for (int s = 0; s < squarings; ++s) E = E * E;
    CHECK((T.matrix() - E).cwiseAbs().maxCoeff() < 1e-9);
  }
}

TEST_CASE("SE3 composition, inverse, action and adjoint", "[lie]") {
  for (int i = 0; i < 20; ++i) {
    const SE3 A(SO3::exp(randomVector()), randomVector()), B(SO3::exp(randomVector()), randomVector());
    const Eigen::Vector3d p = randomVector();
    CHECK(((A * B).matrix() - A.matrix() * B.matrix()).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(((A * A.inverse()).matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((A * p - (A.matrix() * p.homogeneous()).head<3>()).norm() < 1e-12);
    Vector6d xi;
    xi << randomVector(), randomVector(0.5);
    const SE3 lhs = A * SE3::exp(xi) * A.inverse();
    const SE3 rhs = SE3::exp(A.adjoint() * xi);
    CHECK((lhs.matrix() - rhs.matrix()).cwiseAbs().maxCoeff() < 1e-10);
  }
}

TEST_CASE("SE3 interpolation hits its end points and the geodesic midpoint", "[lie]") {
  const SE3 a(SO3::exp(randomVector()), randomVector()), b(SO3::exp(randomVector()), randomVector());
  CHECK((efio::interpolate(a, b, 0.0).matrix() - a.matrix()).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((efio::interpolate(a, b, 1.0).matrix() - b.matrix()).cwiseAbs().maxCoeff() < 1e-10);
  const SE3 mid = efio::interpolate(a, b, 0.5);
  // Two half steps compose to the whole step.
  const SE3 half = a.inverse() * mid;
  CHECK(((a * half * half).matrix() - b.matrix()).cwiseAbs().maxCoeff() < 1e-10);
  // Pure rotation about a fixed axis interpolates the angle linearly.
  const SO3 r = efio::interpolate(SO3(), SO3::exp(Eigen::Vector3d(0, 0, 1.2)), 0.25);
  CHECK((r.log() - Eigen::Vector3d(0, 0, 0.3)).norm() < 1e-12);
}
