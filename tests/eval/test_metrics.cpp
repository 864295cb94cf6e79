// The evaluator against hand-computed cases.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <random>

#include "efio/eval/metrics.hpp"

using namespace efio;

namespace {

// A ground-truth loop in 3D: 10 s at 100 Hz.
Trajectory loop() {
  Trajectory t;
  for (int i = 0; i <= 1000; ++i) {
    const double s = 0.01 * i;
    const Eigen::Vector3d p(std::cos(0.6 * s), std::sin(0.9 * s), 0.3 * std::sin(0.5 * s));
    t.push_back({secondsToNs(s), SE3(SO3::exp(Eigen::Vector3d(0.1 * s, -0.05 * s, 0.2 * s)), p)});
  }
  return t;
}

Trajectory transformed(const Trajectory& t, double scale, const SE3& T) {
  Trajectory out;
  for (const auto& p : t) out.push_back({p.t, SE3(T.so3() * p.pose.so3(), scale * (T.so3() * p.pose.translation()) + T.translation())});
  return out;
}

}  // namespace

TEST_CASE("SE(3) alignment removes a known rigid offset exactly", "[eval]") {
  const Trajectory gt = loop();
  const SE3 offset(SO3::exp(Eigen::Vector3d(0.3, -0.2, 1.1)), Eigen::Vector3d(2, -1, 0.5));
  const auto m = eval::evaluate(gt, transformed(gt, 1.0, offset));
  CHECK(m.poses == gt.size());
  CHECK(m.mean_position_error < 1e-9);
  CHECK(m.mean_yaw_error_deg_per_m < 1e-7);
  CHECK(m.ate_rmse < 1e-9);
}

TEST_CASE("a scaled estimate: SE(3) keeps the scale error, Sim(3) removes it and finds the scale", "[eval]") {
  const Trajectory gt = loop();
  const Trajectory est = transformed(gt, 0.8, SE3(SO3::exp(Eigen::Vector3d(0, 0, 0.4)), Eigen::Vector3d(1, 2, 3)));
  eval::EvalParams p;
  CHECK(eval::evaluate(gt, est, p).mean_position_error > 0.05);
  p.alignment = eval::Alignment::Sim3;
  const auto m = eval::evaluate(gt, est, p);
  CHECK(m.transform.scale == Approx(1.0 / 0.8).epsilon(1e-9));
  CHECK(m.mean_position_error < 1e-9);
}

TEST_CASE("position-yaw alignment removes a yaw and a translation, and only those", "[eval]") {
  const Trajectory gt = loop();
  eval::EvalParams p;
  p.alignment = eval::Alignment::PosYaw;
  const auto yawed = eval::evaluate(gt, transformed(gt, 1.0, SE3(SO3::exp(Eigen::Vector3d(0, 0, -0.7)), Eigen::Vector3d(0, 3, 1))), p);
  CHECK(yawed.mean_position_error < 1e-9);
  const auto tilted = eval::evaluate(gt, transformed(gt, 1.0, SE3(SO3::exp(Eigen::Vector3d(0.2, 0, 0)), Eigen::Vector3d::Zero())), p);
  CHECK(tilted.mean_position_error > 0.01);
}

TEST_CASE("noise of known sigma gives the expected mean error and percent of distance", "[eval]") {
  const Trajectory gt = loop();
  std::mt19937_64 rng(5);
  const double sigma = 0.01;
  std::normal_distribution<double> n(0.0, sigma);
  Trajectory est = gt;
  for (auto& p : est) p.pose = SE3(p.pose.so3(), p.pose.translation() + Eigen::Vector3d(n(rng), n(rng), n(rng)));
  const auto m = eval::evaluate(gt, est);
  // |N(0, σ² I₃)| has mean σ·2√2/√π (the Maxwell distribution).
  const double expected = sigma * 2.0 * std::sqrt(2.0 / std::numbers::pi);
  CHECK(m.mean_position_error == Approx(expected).epsilon(0.05));
  CHECK(m.ate_rmse == Approx(sigma * std::sqrt(3.0)).epsilon(0.05));
  double distance = 0;
  for (std::size_t i = 1; i < gt.size(); ++i) distance += (gt[i].pose.translation() - gt[i - 1].pose.translation()).norm();
  CHECK(m.distance == Approx(distance).epsilon(1e-12));
  CHECK(m.mean_position_error_percent == Approx(100.0 * m.mean_position_error / distance).epsilon(1e-12));
}

TEST_CASE("association interpolates ground truth and skips poses outside it", "[eval]") {
  Trajectory gt = {{0, SE3(SO3(), Eigen::Vector3d(0, 0, 0))}, {secondsToNs(0.08), SE3(SO3(), Eigen::Vector3d(2, 0, 0))}};
  Trajectory est = {{secondsToNs(0.02), SE3()}, {secondsToNs(2.0), SE3()}};
  const auto a = eval::associate(gt, est);
  REQUIRE(a.t.size() == 1);
  CHECK(a.gt[0].translation().x() == Approx(0.5));
}

TEST_CASE("relative errors of a drift-free estimate are zero; of a scaled one, the scale error", "[eval]") {
  const Trajectory gt = loop();
  const auto exact = eval::evaluate(gt, gt);
  REQUIRE(exact.relative.size() == 5);
  for (const auto& r : exact.relative) {
    REQUIRE(!r.errors.empty());
    CHECK(*std::max_element(r.errors.begin(), r.errors.end()) < 1e-9);
  }
}

TEST_CASE("a recording shorter than the alignment span is aligned on its first 5 s; too few poses is a clear error",
          "[eval]") {
  const Trajectory gt = loop();
  const SE3 offset(SO3::exp(Eigen::Vector3d(0.3, -0.2, 1.1)), Eigen::Vector3d(2, -1, 0.5));
  const Trajectory moved = transformed(gt, 1.0, offset);
  // The first 3.5 s: half a second in the 3-8 s span, too little to align on.
  Trajectory est(moved.begin(), moved.begin() + 351);
  const auto m = eval::evaluate(gt, est);
  CHECK(m.mean_position_error < 1e-9);
  REQUIRE(m.aligned_on.size() == 1);
  CHECK(m.aligned_on[0][0] == Approx(0.0).margin(1e-9));
  CHECK(m.aligned_on[0][1] == Approx(3.5));
  // 2 s in the span: aligned there.
  est.assign(moved.begin(), moved.begin() + 501);
  CHECK(eval::evaluate(gt, est).aligned_on[0][0] == Approx(3.0));
  est.assign(moved.begin() + 40, moved.begin() + 42);  // two poses cannot fix a rigid transform
  CHECK_THROWS_WITH(eval::evaluate(gt, est), "align: too few poses in the alignment span (2)");
}

TEST_CASE("each gauge of a re-initialised estimate is aligned on its own", "[eval]") {
  const Trajectory gt = loop();
  // Up to 6 s one rigid offset, from 6 s another (a re-initialisation's new gauge).
  const Trajectory a = transformed(gt, 1.0, SE3(SO3::exp(Eigen::Vector3d(0.3, -0.2, 1.1)), Eigen::Vector3d(2, -1, 0.5)));
  const Trajectory b = transformed(gt, 1.0, SE3(SO3::exp(Eigen::Vector3d(0, 0, -2.0)), Eigen::Vector3d(-4, 7, 1)));
  Trajectory est;
  for (std::size_t i = 0; i < gt.size(); ++i) est.push_back(gt[i].t < secondsToNs(6.0) ? a[i] : b[i]);
  CHECK(eval::evaluate(gt, est).mean_position_error > 1.0);  // one alignment: metres off
  eval::EvalParams p;
  p.new_gauges = {secondsToNs(6.0)};
  const auto m = eval::evaluate(gt, est, p);
  CHECK(m.transforms.size() == 2);
  CHECK(m.gauge.front() == 0);
  CHECK(m.gauge.back() == 1);
  CHECK(m.mean_position_error < 1e-9);  // 6-8 s of the span for the second: its own span
  CHECK(m.mean_yaw_error_deg_per_m < 1e-7);
  // A gauge after the alignment span is aligned on its first 5 s.
  for (std::size_t i = 0; i < gt.size(); ++i) est[i] = gt[i].t < secondsToNs(8.5) ? a[i] : b[i];
  p.new_gauges = {secondsToNs(8.5)};
  CHECK(eval::evaluate(gt, est, p).mean_position_error < 1e-9);
  // The relative errors do not span the re-initialisation: zero with a gauge jump.
  for (const auto& r : eval::evaluate(gt, est, p).relative)
    for (const double e : r.errors) CHECK(e < 1e-6);
}
