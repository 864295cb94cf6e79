#include <catch2/catch.hpp>

#include <random>

#include "efio/imu/preintegration.hpp"
#include "efio/imu/propagation.hpp"
#include "../test_helpers.hpp"
#include "imu_test_motion.hpp"

using efio::ImuSample;
using efio::SO3;
using efio::imu::Bias;
using efio::imu::Preintegration;

namespace {

const efio::camera::ImuNoise kNoise{};  // efio's defaults (the ECD values)

std::vector<ImuSample> constantSamples(const Eigen::Vector3d& acc, const Eigen::Vector3d& gyro, double T,
                                       double rate = 1000.0) {
  std::vector<ImuSample> s;
  const int n = static_cast<int>(std::lround(T * rate));
  for (int k = 0; k <= n; ++k) s.push_back({efio::secondsToNs(k / rate), acc, gyro});
  return s;
}

// ∫_0^T Exp(t ω) dt and ∫_0^T t Exp(t ω) dt for rotation about a fixed axis, closed form.
void rotationIntegrals(const Eigen::Vector3d& omega, double T, Eigen::Matrix3d& I0, Eigen::Matrix3d& I1) {
  const double w = omega.norm();
  const Eigen::Matrix3d N = efio::hat(omega / w), N2 = N * N, I = Eigen::Matrix3d::Identity();
  const double s = std::sin(w * T), c = std::cos(w * T);
  I0 = T * I + (1 - c) / w * N + (T - s / w) * N2;
  const double ts = (s - w * T * c) / (w * w), tc = (c + w * T * s - 1) / (w * w);
  I1 = T * T / 2 * I + ts * N + (T * T / 2 - tc) * N2;
}

}  // namespace

TEST_CASE("preintegration of a constant angular rate is the exponential", "[imu]") {
  const Eigen::Vector3d w(0.3, -1.2, 2.0);
  const Preintegration pi(kNoise, Bias{}, constantSamples(Eigen::Vector3d::Zero(), w, 1.5));
  CHECK(pi.dt() == 1'500'000'000);
  CHECK((pi.deltaR().inverse() * SO3::exp(w * 1.5)).log().norm() < 1e-9);  // angle 3.5 rad: past π
  CHECK(pi.deltaV().norm() < 1e-12);
  CHECK(pi.deltaP().norm() < 1e-12);
}

TEST_CASE("preintegration of a constant acceleration is the closed form", "[imu]") {
  const Eigen::Vector3d a(1.0, -2.0, 9.81);
  const double T = 0.8;
  const Preintegration pi(kNoise, Bias{}, constantSamples(a, Eigen::Vector3d::Zero(), T));
  CHECK(pi.deltaR().log().norm() < 1e-12);
  CHECK((pi.deltaV() - a * T).norm() < 1e-10);
  CHECK((pi.deltaP() - 0.5 * a * T * T).norm() < 1e-10);
}

TEST_CASE("preintegration of constant rate and acceleration together", "[imu]") {
  const Eigen::Vector3d w(0.5, 0.2, -1.5), a(0.7, 2.0, 9.0);
  const double T = 1.0;
  const Preintegration pi(kNoise, Bias{}, constantSamples(a, w, T));
  Eigen::Matrix3d I0, I1;
  rotationIntegrals(w, T, I0, I1);
  // Δv = ∫ Exp(tω) a dt; Δp = ∫∫ = ∫ (T − t) Exp(tω) a dt.
  const Eigen::Vector3d dv = I0 * a, dp = (T * I0 - I1) * a;
  INFO("dv " << pi.deltaV().transpose() << " expected " << dv.transpose());
  CHECK((pi.deltaR().log() - w * T).norm() < 1e-9);
  CHECK((pi.deltaV() - dv).norm() < 1e-6);  // midpoint: O(dt²)
  CHECK((pi.deltaP() - dp).norm() < 1e-6);
}

TEST_CASE("bias Jacobians match central differences", "[imu][jacobian]") {
  const efio::test::CircleMotion motion;
  const auto samples = motion.samples(0.2, 0.45);
  Bias b0;
  b0.gyro = Eigen::Vector3d(0.01, -0.02, 0.005);
  b0.acc = Eigen::Vector3d(0.1, 0.05, -0.08);
  const Preintegration pi(kNoise, b0, samples);
  const double h = 1e-6;
  Eigen::Matrix<double, 9, 6> J_num;
  for (int k = 0; k < 6; ++k) {
    Bias bp = b0, bm = b0;
    if (k < 3) {
      bp.gyro[k] += h;
      bm.gyro[k] -= h;
    } else {
      bp.acc[k - 3] += h;
      bm.acc[k - 3] -= h;
    }
    const Preintegration p(kNoise, bp, samples), m(kNoise, bm, samples);
    J_num.block<3, 1>(0, k) = ((pi.deltaR().inverse() * p.deltaR()).log() - (pi.deltaR().inverse() * m.deltaR()).log()) / (2 * h);
    J_num.block<3, 1>(3, k) = (p.deltaV() - m.deltaV()) / (2 * h);
    J_num.block<3, 1>(6, k) = (p.deltaP() - m.deltaP()) / (2 * h);
  }
  INFO("analytic\n" << pi.biasJacobian() << "\nnumeric\n" << J_num);
  CHECK((pi.biasJacobian() - J_num).cwiseAbs().maxCoeff() < 1e-7);
}

TEST_CASE("first-order bias correction matches re-integration to second order", "[imu]") {
  const efio::test::CircleMotion motion;
  const auto samples = motion.samples(0.0, 0.2);
  Preintegration pi(kNoise, Bias{}, samples);
  Bias b;
  b.gyro = Eigen::Vector3d(2e-3, -1e-3, 3e-3);
  b.acc = Eigen::Vector3d(0.02, -0.03, 0.01);
  // The error of the correction is second order: halving the bias change quarters it.
  auto correctionError = [&](double scale) {
    Bias bs;
    bs.gyro = scale * b.gyro;
    bs.acc = scale * b.acc;
    const Preintegration exact(kNoise, bs, samples);
    return Eigen::Vector3d((pi.deltaR(bs).inverse() * exact.deltaR()).log().norm(),
                           (pi.deltaV(bs) - exact.deltaV()).norm(), (pi.deltaP(bs) - exact.deltaP()).norm());
  };
  const Eigen::Vector3d e1 = correctionError(1.0), e2 = correctionError(0.5);
  INFO("errors at full and half bias change: " << e1.transpose() << " / " << e2.transpose());
  CHECK(e1.maxCoeff() < 1e-5);
  for (int i = 0; i < 3; ++i) CHECK(e1[i] > 3.5 * e2[i]);
  // Within the thresholds the measurement is kept; beyond them it is re-integrated.
  CHECK_FALSE(pi.updateBias(b));
  Bias far = b;
  far.gyro.x() = 0.05;
  CHECK(pi.updateBias(far));
  CHECK((pi.deltaR().inverse() * Preintegration(kNoise, far, samples).deltaR()).log().norm() < 1e-12);
  CHECK(pi.bias().gyro.x() == 0.05);
}

TEST_CASE("preintegrated covariance agrees with a Monte-Carlo estimate", "[imu]") {
  const efio::test::CircleMotion motion;
  const auto truth = motion.samples(0.0, 0.1);  // 100 samples at 1 kHz
  efio::camera::ImuNoise noise;
  noise.gyro_noise_density = 0.01;
  noise.acc_noise_density = 0.05;
  const auto d = efio::imu::discretize(noise, 1e-3);
  const Preintegration reference(noise, Bias{}, truth);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  const int runs = 3000;
  std::vector<Eigen::Matrix<double, 9, 1>> errors;
  Eigen::Matrix<double, 9, 1> mean = Eigen::Matrix<double, 9, 1>::Zero();
  for (int r = 0; r < runs; ++r) {
    auto noisy = truth;
    for (auto& s : noisy) {
      s.gyro += d.gyro_sigma * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      s.acc += d.acc_sigma * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    }
    const Preintegration pi(noise, Bias{}, noisy);
    Eigen::Matrix<double, 9, 1> e;
    e << (reference.deltaR().inverse() * pi.deltaR()).log(), pi.deltaV() - reference.deltaV(), pi.deltaP() - reference.deltaP();
    errors.push_back(e);
    mean += e / runs;
  }
  efio::imu::Matrix9d mc = efio::imu::Matrix9d::Zero();
  for (const auto& e : errors) mc += (e - mean) * (e - mean).transpose() / (runs - 1);
  const auto& cov = reference.covariance();
  // Variances within 10 % (the standard error of a variance from 3000 runs is 2.6 %),
  // correlations within 0.1.
  for (int i = 0; i < 9; ++i) {
    INFO("variance " << i << ": predicted " << cov(i, i) << " Monte-Carlo " << mc(i, i));
    CHECK(mc(i, i) == Approx(cov(i, i)).epsilon(0.10));
  }
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < i; ++j) {
      const double rho_pred = cov(i, j) / std::sqrt(cov(i, i) * cov(j, j));
      const double rho_mc = mc(i, j) / std::sqrt(mc(i, i) * mc(j, j));
      INFO("correlation " << i << "," << j);
      CHECK(std::abs(rho_pred - rho_mc) < 0.1);
    }
}

TEST_CASE("preintegration rejects samples out of time order", "[imu]") {
  Preintegration pi(kNoise, Bias{});
  const ImuSample a{1000, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}, b{500, a.acc, a.gyro};
  CHECK_THROWS_WITH(pi.integrate(a, b), "Preintegration: IMU samples out of time order");
}
