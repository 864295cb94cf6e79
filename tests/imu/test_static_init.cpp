#include <catch2/catch.hpp>

#include <random>

#include "efio/imu/static_init.hpp"

using efio::ImuSample;
using efio::imu::StaticInitializer;
using Status = efio::imu::StaticInitializer::Status;

namespace {

const efio::camera::ImuNoise kNoise{};  // the ECD values: σ_acc 0.25 m/s², σ_gyro 0.038 rad/s per sample

struct StillData {
  efio::SO3 R_W_B;
  Eigen::Vector3d bg{0.012, -0.007, 0.02};
  Eigen::Vector3d ba_along_gravity;
  std::vector<ImuSample> samples;
};

StillData stillData(double roll, double pitch, double duration, unsigned seed) {
  StillData d;
  d.R_W_B = efio::SO3::exp(Eigen::Vector3d(0, 0, 0.7)) * efio::SO3::exp(Eigen::Vector3d(0, pitch, 0)) *
            efio::SO3::exp(Eigen::Vector3d(roll, 0, 0));
  const Eigen::Vector3d up_B = d.R_W_B.inverse() * Eigen::Vector3d::UnitZ();
  d.ba_along_gravity = 0.08 * up_B;
  const auto n = efio::imu::discretize(kNoise, 1e-3);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int k = 0; k <= static_cast<int>(duration * 1000); ++k) {
    ImuSample s;
    s.t = efio::milliseconds(k);
    s.acc = efio::imu::kGravity * up_B + d.ba_along_gravity + n.acc_sigma * Eigen::Vector3d(g(rng), g(rng), g(rng));
    s.gyro = d.bg + n.gyro_sigma * Eigen::Vector3d(g(rng), g(rng), g(rng));
    d.samples.push_back(s);
  }
  return d;
}

double tiltErrorDeg(const efio::SO3& a, const efio::SO3& b) {
  const Eigen::Vector3d za = a.inverse() * Eigen::Vector3d::UnitZ(), zb = b.inverse() * Eigen::Vector3d::UnitZ();
  return std::acos(std::min(1.0, za.dot(zb))) * 180.0 / M_PI;
}

}  // namespace

TEST_CASE("static initialisation recovers roll, pitch and biases from still data", "[imu][init]") {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const double roll = 0.1 * seed - 0.3, pitch = 0.4 - 0.15 * seed;
    const StillData d = stillData(roll, pitch, 1.5, seed);
    StillData copy = d;
    StaticInitializer init(kNoise);
    REQUIRE(init.add(d.samples) == Status::Initialized);
    const auto& s = init.state();
    INFO(init.reason());
    CHECK(tiltErrorDeg(s.T_W_B.so3(), d.R_W_B) < 0.1);
    // Yaw is set to zero: the body x axis projects onto +x of W.
    const Eigen::Vector3d x_W = s.T_W_B.so3() * Eigen::Vector3d::UnitX();
    CHECK(std::abs(std::atan2(x_W.y(), x_W.x())) < 1e-9);
    // The gyro bias within 4 standard errors of the mean of ~1000 samples.
    const double gyro_se = efio::imu::discretize(kNoise, 1e-3).gyro_sigma / std::sqrt(1000.0);
    CHECK((s.bias.gyro - d.bg).cwiseAbs().maxCoeff() < 4 * gyro_se);
    const double acc_se = efio::imu::discretize(kNoise, 1e-3).acc_sigma / std::sqrt(1000.0);
    CHECK((s.bias.acc - d.ba_along_gravity).norm() < 4 * acc_se * std::sqrt(3.0));
    CHECK(s.v_W.norm() == 0.0);
    CHECK(init.stillDuration() >= efio::milliseconds(1000));
  }
}

TEST_CASE("static initialisation refuses while the sensor moves", "[imu][init]") {
  StillData d = stillData(0.0, 0.0, 1.5, 11);
  for (auto& s : d.samples) {  // hand-held shaking: 0.5 m/s² at 2 Hz, 0.3 rad/s at 1.5 Hz
    const double t = efio::nsToSeconds(s.t);
    s.acc.x() += 0.5 * std::sin(2 * M_PI * 2.0 * t);
    s.gyro.z() += 0.3 * std::sin(2 * M_PI * 1.5 * t);
  }
  StaticInitializer init(kNoise);
  CHECK(init.add(d.samples) == Status::Moving);
  CHECK(init.reason().rfind("sensor is moving: ", 0) == 0);
}

TEST_CASE("static initialisation reports a first still interval that is too short", "[imu][init]") {
  StillData d = stillData(0.05, -0.02, 1.5, 12);
  for (auto& s : d.samples) {
    const double t = efio::nsToSeconds(s.t);
    if (t > 0.4) s.acc.y() += 2.0 * std::sin(2 * M_PI * 3.0 * (t - 0.4));
  }
  StaticInitializer init(kNoise);
  CHECK(init.add(d.samples) == Status::Moving);  // the last word is: still moving
  StaticInitializer first(kNoise);
  const auto prefix = std::span<const ImuSample>(d.samples).first(650);
  CHECK(first.add(prefix) == Status::StaticIntervalTooShort);
  CHECK_THAT(first.reason(), Catch::StartsWith("the first static interval lasted only 0.40 s, 1.00 s are needed; then "));
}
