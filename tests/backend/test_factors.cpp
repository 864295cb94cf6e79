// Ceres pulls in glog, whose CHECK macro would replace Catch's: include it first.
#include <ceres/autodiff_cost_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include "efio/backend/factors.hpp"
#undef CHECK

#include <catch2/catch.hpp>

#include "efio/imu/propagation.hpp"
#include "../imu/imu_test_motion.hpp"
#include "../test_helpers.hpp"

using efio::backend::ImuFactor;
using efio::backend::PoseManifold;
using efio::backend::ReprojectionFactor;

namespace {

const efio::camera::ImuNoise kNoise{};

efio::imu::NavState trueState(const efio::test::CircleMotion& m, double t, const efio::imu::Bias& b) {
  efio::imu::NavState s;
  s.t = efio::secondsToNs(t);
  s.T_W_B = efio::SE3(m.rotation(t), m.position(t));
  s.v_W = m.velocity(t);
  s.bias = b;
  return s;
}

void toSpeed(const efio::imu::NavState& s, double* speed) {
  for (int k = 0; k < 3; ++k) {
    speed[k] = s.v_W[k];
    speed[3 + k] = s.bias.gyro[k];
    speed[6 + k] = s.bias.acc[k];
  }
}

// Biased samples of the motion: what an IMU with biases b reads.
std::vector<efio::ImuSample> biasedSamples(const efio::test::CircleMotion& m, double t0, double t1, const efio::imu::Bias& b) {
  auto s = m.samples(t0, t1);
  for (auto& x : s) {
    x.gyro += b.gyro;
    x.acc += b.acc;
  }
  return s;
}

// Largest relative difference between a cost function's Jacobians (ambient, times the
// manifold's PlusJacobian) and central differences taken through the manifold's Plus.
// (ceres::GradientChecker differentiates in the ambient space, where Eigen's quaternion
// product is not a rotation off the unit sphere; these differences stay on it.)
double jacobianError(const ceres::CostFunction& f, const std::vector<double*>& params,
                     const std::vector<const ceres::Manifold*>& manifolds) {
  const int m = f.num_residuals();
  const auto& sizes = f.parameter_block_sizes();
  std::vector<std::vector<double>> J(sizes.size());
  std::vector<double*> Jp;
  for (std::size_t b = 0; b < sizes.size(); ++b) {
    J[b].resize(static_cast<std::size_t>(m * sizes[b]));
    Jp.push_back(J[b].data());
  }
  std::vector<double> r(static_cast<std::size_t>(m)), rp(r), rm(r);
  f.Evaluate(params.data(), r.data(), Jp.data());
  double worst = 0;
  for (std::size_t b = 0; b < sizes.size(); ++b) {
    const int n = sizes[b];
    const int t = manifolds[b] ? manifolds[b]->TangentSize() : n;
    std::vector<double> plus(static_cast<std::size_t>(n * t), 0.0);
    if (manifolds[b]) {
      manifolds[b]->PlusJacobian(params[b], plus.data());
    } else {
      for (int i = 0; i < n; ++i) plus[static_cast<std::size_t>(i * t + i)] = 1.0;
    }
    const std::vector<double> x(params[b], params[b] + n);
    for (int c = 0; c < t; ++c) {
      const double h = 1e-6;
      std::vector<double> delta(static_cast<std::size_t>(t), 0.0), xp(x), xm(x);
      for (int s = -1; s <= 1; s += 2) {
        delta[static_cast<std::size_t>(c)] = s * h;
        auto& out = s > 0 ? xp : xm;
        if (manifolds[b]) {
          manifolds[b]->Plus(x.data(), delta.data(), out.data());
        } else {
          out = x;
          out[static_cast<std::size_t>(c)] += s * h;
        }
      }
      std::copy(xp.begin(), xp.end(), params[b]);
      f.Evaluate(params.data(), rp.data(), nullptr);
      std::copy(xm.begin(), xm.end(), params[b]);
      f.Evaluate(params.data(), rm.data(), nullptr);
      std::copy(x.begin(), x.end(), params[b]);
      for (int i = 0; i < m; ++i) {
        double user = 0;
        for (int k = 0; k < n; ++k) user += J[b][static_cast<std::size_t>(i * n + k)] * plus[static_cast<std::size_t>(k * t + c)];
        const double numeric = (rp[static_cast<std::size_t>(i)] - rm[static_cast<std::size_t>(i)]) / (2 * h);
        worst = std::max(worst, std::abs(user - numeric) / std::max(1.0, std::abs(numeric)));
      }
    }
  }
  return worst;
}

}  // namespace

TEST_CASE("the IMU factor vanishes on states related by the preintegrated motion", "[backend]") {
  const efio::test::CircleMotion motion;
  efio::imu::Bias b;
  b.gyro = Eigen::Vector3d(0.01, -0.02, 0.005);
  b.acc = Eigen::Vector3d(0.05, 0.02, -0.03);
  const auto samples = biasedSamples(motion, 0.3, 0.35, b);
  const efio::imu::Preintegration pi(kNoise, b, samples);
  const auto si = trueState(motion, 0.3, b);
  const auto sj = efio::imu::predict(si, pi);
  double pose_i[7], pose_j[7], speed_i[9], speed_j[9], r[15];
  efio::backend::toBlock(si.T_W_B, pose_i);
  efio::backend::toBlock(sj.T_W_B, pose_j);
  toSpeed(si, speed_i);
  toSpeed(sj, speed_j);
  const ImuFactor factor(pi, kNoise, efio::imu::gravityWorld());
  using Residual = Eigen::Map<Eigen::Matrix<double, 15, 1>>;
  REQUIRE(factor(pose_i, speed_i, pose_j, speed_j, r));
  CHECK(Residual(r).norm() < 1e-6);
  // ... and the true end state agrees too (the midpoint rule is exact to ~1e-7 here).
  efio::backend::toBlock(trueState(motion, 0.35, b).T_W_B, pose_j);
  toSpeed(trueState(motion, 0.35, b), speed_j);
  REQUIRE(factor(pose_i, speed_i, pose_j, speed_j, r));
  CHECK(Residual(r).norm() < 0.05);
}

TEST_CASE("IMU and reprojection factor Jacobians match numerical differences on the manifold", "[backend][jacobian]") {
  const efio::test::CircleMotion motion;
  efio::imu::Bias b;
  b.gyro = Eigen::Vector3d(0.01, -0.02, 0.005);
  const auto samples = biasedSamples(motion, 0.5, 0.55, b);
  const efio::imu::Preintegration pi(kNoise, b, samples);
  std::unique_ptr<ceres::CostFunction> imu(ImuFactor::create(pi, kNoise, efio::imu::gravityWorld()));
  PoseManifold pose_manifold;
  const std::vector<const ceres::Manifold*> imu_manifolds = {&pose_manifold, nullptr, &pose_manifold, nullptr};
  for (int trial = 0; trial < 5; ++trial) {
    // States away from the solution, so every residual and Jacobian term is exercised.
    auto si = trueState(motion, 0.5, b), sj = trueState(motion, 0.55, b);
    si.T_W_B = si.T_W_B * efio::SE3::exp((efio::Vector6d() << efio::test::randomVector(0.05), efio::test::randomVector(0.05)).finished());
    sj.v_W += efio::test::randomVector(0.1);
    sj.bias.acc += efio::test::randomVector(0.05);
    double pose_i[7], pose_j[7], speed_i[9], speed_j[9];
    efio::backend::toBlock(si.T_W_B, pose_i);
    efio::backend::toBlock(sj.T_W_B, pose_j);
    toSpeed(si, speed_i);
    toSpeed(sj, speed_j);
    const double error = jacobianError(*imu, {pose_i, speed_i, pose_j, speed_j}, imu_manifolds);
    INFO("IMU factor: largest Jacobian error " << error);
    CHECK(error < 1e-5);
  }
  // Reprojection through the DAVIS radtan camera.
  efio::camera::Distortion d;
  d.type = efio::camera::DistortionType::RadTan;
  d.k = {-0.38, 0.19, -0.001, -0.0006, 0.0};
  const efio::camera::Camera cam(240, 180, 199.4, 199.7, 133.8, 114.0, d);
  const efio::SE3 T_B_C(efio::SO3::exp(Eigen::Vector3d(0.01, -0.02, 0.005)), Eigen::Vector3d(0.007, 0.001, 0.034));
  const std::vector<const ceres::Manifold*> reproj_manifolds = {&pose_manifold, nullptr};
  for (int trial = 0; trial < 5; ++trial) {
    const efio::SE3 T_W_B(efio::SO3::exp(efio::test::randomVector(0.3)), efio::test::randomVector(0.5));
    const efio::SE3 T_W_C = T_W_B * T_B_C;
    const Eigen::Vector3d p_W = T_W_C * (efio::test::uniform(1.0, 3.0) * Eigen::Vector3d(efio::test::uniform(-0.4, 0.4), efio::test::uniform(-0.3, 0.3), 1.0));
    const auto z = cam.project(T_W_C.inverse() * p_W);
    REQUIRE(z);
    std::unique_ptr<ceres::CostFunction> reproj(ReprojectionFactor::create(cam, T_B_C, *z + Eigen::Vector2d(0.7, -0.4), 0.5));
    double pose[7], point[3] = {p_W.x(), p_W.y(), p_W.z()};
    efio::backend::toBlock(T_W_B, pose);
    const double* params[] = {pose, point};
    double r[2];
    reproj->Evaluate(params, r, nullptr);
    CHECK(r[0] == Approx(0.7 / 0.5).margin(1e-9));  // the residual is the whitened offset
    CHECK(r[1] == Approx(-0.4 / 0.5).margin(1e-9));
    const double error = jacobianError(*reproj, {pose, point}, reproj_manifolds);
    INFO("reprojection factor: largest Jacobian error " << error);
    CHECK(error < 1e-5);
  }
}

// The priors of the window, with their analytic values and against numerical differences.
TEST_CASE("the prior factors have their values and Jacobians on the manifold", "[backend]") {
  using namespace efio::backend;
  const PoseManifold pose_manifold;
  const efio::SE3 T(efio::SO3::exp(Eigen::Vector3d(0.2, -0.1, 0.4)), Eigen::Vector3d(1.0, -2.0, 0.5));
  double pose[7], speed[9] = {0.1, -0.2, 0.3, 0.01, 0.02, 0.03, 0.1, 0.2, 0.3};
  efio::backend::toBlock(T, pose);
  const auto check = [&](const ceres::CostFunction& f, const std::vector<double*>& blocks,
                         const std::vector<const ceres::Manifold*>& manifolds, const std::vector<double>& expected) {
    std::vector<double> r(expected.size());
    std::vector<double*> b = blocks;
    f.Evaluate(b.data(), r.data(), nullptr);
    for (std::size_t k = 0; k < expected.size(); ++k) CHECK(r[k] == Approx(expected[k]).margin(1e-12));
    const double error = jacobianError(f, blocks, manifolds);
    INFO("largest Jacobian error " << error);
    CHECK(error < 1e-6);
  };
  check(ceres::AutoDiffCostFunction<ZeroVelocityPrior, 3, 9>(new ZeroVelocityPrior{100.0}), {speed}, {nullptr}, {10, -20, 30});
  check(ceres::AutoDiffCostFunction<HoldPositionPrior, 3, 7>(new HoldPositionPrior{Eigen::Vector3d(1.0, -2.5, 0.0), 200.0}),
        {pose}, {&pose_manifold}, {0, 100, 100});
  BiasPrior bias;
  bias.b0 << 0.01, 0.0, 0.0, 0.1, 0.2, 0.0;
  bias.inv_sigma << 1, 2, 3, 4, 5, 6;
  check(ceres::AutoDiffCostFunction<BiasPrior, 6, 9>(new BiasPrior(bias)), {speed}, {nullptr}, {0, 0.04, 0.09, 0, 0, 1.8});
  // A pose yawed by 0.05 rad from the gauge's: the yaw residual is 0.05 / σ.
  const efio::SE3 T0(efio::SO3::exp(Eigen::Vector3d(0, 0, -0.05)) * T.so3(), T.translation() - Eigen::Vector3d(0.01, 0, 0));
  check(ceres::AutoDiffCostFunction<GaugePrior, 4, 7>(new GaugePrior{T0.quaternion(), T0.translation(), 10.0}), {pose},
        {&pose_manifold}, {0.1, 0, 0, 0.5});
}

TEST_CASE("IMU factors alone pull perturbed states back onto the motion", "[backend]") {
  const efio::test::CircleMotion motion;
  const efio::imu::Bias b;
  constexpr int kFrames = 6;
  std::vector<std::array<double, 7>> poses(kFrames);
  std::vector<std::array<double, 9>> speeds(kFrames);
  ceres::Problem problem;
  std::vector<efio::imu::Preintegration> pis;
  for (int k = 0; k < kFrames; ++k) {
    const double t = 0.2 + 0.05 * k;
    auto s = trueState(motion, t, b);
    if (k > 0) {  // perturb every state but the first
      s.T_W_B = s.T_W_B * efio::SE3::exp((efio::Vector6d() << efio::test::randomVector(0.02), efio::test::randomVector(0.02)).finished());
      s.v_W += efio::test::randomVector(0.05);
    }
    efio::backend::toBlock(s.T_W_B, poses[k].data());
    toSpeed(s, speeds[k].data());
    problem.AddParameterBlock(poses[k].data(), 7, new PoseManifold);
    problem.AddParameterBlock(speeds[k].data(), 9);
    if (k > 0) {
      const efio::imu::Preintegration pi(kNoise, b, motion.samples(t - 0.05, t));
      problem.AddResidualBlock(ImuFactor::create(pi, kNoise, efio::imu::gravityWorld()), nullptr, poses[k - 1].data(),
                               speeds[k - 1].data(), poses[k].data(), speeds[k].data());
    }
  }
  problem.SetParameterBlockConstant(poses[0].data());
  problem.SetParameterBlockConstant(speeds[0].data());
  ceres::Solver::Options options;
  options.max_num_iterations = 50;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  INFO(summary.BriefReport());
  for (int k = 1; k < kFrames; ++k) {
    const auto truth = trueState(motion, 0.2 + 0.05 * k, b);
    const efio::SE3 T = efio::backend::fromBlock(poses[k].data());
    CHECK((T.translation() - truth.T_W_B.translation()).norm() < 1e-4);
    CHECK((T.so3().inverse() * truth.T_W_B.so3()).log().norm() < 1e-5);
  }
}
