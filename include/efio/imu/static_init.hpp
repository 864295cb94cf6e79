#pragma once
// Static initialisation: waits for a still interval at the start, then estimates roll and
// pitch from gravity, the gyro bias, and the accelerometer bias along gravity (the only
// observable direction: a bias across gravity is indistinguishable from a tilt). Yaw is
// unobservable and set to zero.
#include <cmath>
#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "efio/core/imu_sample.hpp"
#include "efio/imu/noise.hpp"
#include "efio/imu/propagation.hpp"

namespace efio::imu {

struct StaticInitParams {
  Duration window = milliseconds(1000);  ///< still time needed to initialise
  Duration block = milliseconds(100);    ///< stillness is judged per block of this length
  /// A block is still when the std of its samples stays below factor·σ_sample + margin
  /// (σ_sample from the rig's noise densities) and its mean stays within the same bound
  /// of the first still block's mean.
  double noise_factor = 3.0;
  double acc_margin = 0.05;    ///< m/s²
  double gyro_margin = 0.01;   ///< rad/s
  double gravity = kGravity;   ///< m/s²
};

class StaticInitializer {
 public:
  enum class Status {
    Collecting,              ///< not enough still data yet
    Initialized,             ///< state() is valid
    Moving,                  ///< the sensor moves: reason() says how much
    StaticIntervalTooShort,  ///< the first still interval ended before `window`
  };

  StaticInitializer(const camera::ImuNoise& noise, StaticInitParams params = {})
      : noise_(noise), params_(params) {}

  /// Feeds samples in time order; returns the status after them.
  Status add(std::span<const ImuSample> samples) {
    for (const auto& s : samples) {
      if (status_ == Status::Initialized) break;
      block_.push_back(s);
      if (block_.back().t - block_.front().t >= params_.block) closeBlock();
    }
    return status_;
  }

  Status status() const { return status_; }
  const std::string& reason() const { return reason_; }
  /// The initial state at the end of the still interval (valid when Initialized).
  const NavState& state() const { return state_; }
  /// Duration of the still interval used.
  Duration stillDuration() const { return still_.empty() ? 0 : still_.back().t - still_.front().t; }

 private:
  struct Stats {
    Eigen::Vector3d acc_mean, gyro_mean;
    double acc_std, gyro_std;
  };

  static Stats statistics(std::span<const ImuSample> s) {
    Stats st{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.0, 0.0};
    for (const auto& x : s) {
      st.acc_mean += x.acc;
      st.gyro_mean += x.gyro;
    }
    const double n = static_cast<double>(s.size());
    st.acc_mean /= n;
    st.gyro_mean /= n;
    for (const auto& x : s) {
      st.acc_std += (x.acc - st.acc_mean).squaredNorm();
      st.gyro_std += (x.gyro - st.gyro_mean).squaredNorm();
    }
    st.acc_std = std::sqrt(st.acc_std / (3.0 * n));  // per-axis std
    st.gyro_std = std::sqrt(st.gyro_std / (3.0 * n));
    return st;
  }

  void closeBlock() {
    const double dt = nsToSeconds(block_.back().t - block_.front().t) / static_cast<double>(block_.size() - 1);
    const DiscreteNoise d = discretize(noise_, dt);
    const double acc_bound = params_.noise_factor * d.acc_sigma + params_.acc_margin;
    const double gyro_bound = params_.noise_factor * d.gyro_sigma + params_.gyro_margin;
    const Stats st = statistics(block_);
    char why[200] = "";
    if (st.acc_std > acc_bound) {
      std::snprintf(why, sizeof why, "accelerometer std %.3f m/s^2 > %.3f", st.acc_std, acc_bound);
    } else if (st.gyro_std > gyro_bound) {
      std::snprintf(why, sizeof why, "gyro std %.4f rad/s > %.4f", st.gyro_std, gyro_bound);
    } else if (!still_.empty()) {
      const Stats first = statistics(std::span<const ImuSample>(still_).first(first_block_size_));
      // The mean of a block varies by σ/√n; allow the same factor on that, plus the margin.
      const double n = static_cast<double>(block_.size());
      if ((st.acc_mean - first.acc_mean).norm() > params_.noise_factor * d.acc_sigma / std::sqrt(n) * 2 + params_.acc_margin)
        std::snprintf(why, sizeof why, "mean acceleration changed by %.3f m/s^2", (st.acc_mean - first.acc_mean).norm());
      else if ((st.gyro_mean - first.gyro_mean).norm() > params_.noise_factor * d.gyro_sigma / std::sqrt(n) * 2 + params_.gyro_margin)
        std::snprintf(why, sizeof why, "mean angular rate changed by %.4f rad/s", (st.gyro_mean - first.gyro_mean).norm());
    }
    const Timestamp block_end = block_.back().t;
    if (why[0] == '\0') {
      if (still_.empty()) first_block_size_ = block_.size();
      still_.insert(still_.end(), block_.begin(), block_.end());
      block_.clear();
      if (stillDuration() >= params_.window) initialize();
      return;
    }
    char at[64];
    std::snprintf(at, sizeof at, " (block ending at t = %.3f s)", nsToSeconds(block_end));
    if (!still_.empty() && !reported_short_) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "the first static interval lasted only %.2f s, %.2f s are needed; ",
                    nsToSeconds(stillDuration()), nsToSeconds(params_.window));
      reason_ = buf + std::string("then ") + why + at;
      status_ = Status::StaticIntervalTooShort;
      reported_short_ = true;
    } else {
      reason_ = std::string("sensor is moving: ") + why + at;
      status_ = Status::Moving;
    }
    still_.clear();
    block_.clear();
  }

  void initialize() {
    const Stats st = statistics(still_);
    const Eigen::Vector3d up_B = st.acc_mean.normalized();  // specific force at rest points up
    // R_W_B with zero yaw that maps the measured up direction to +z of W.
    const Eigen::Quaterniond q_tilt = Eigen::Quaterniond::FromTwoVectors(up_B, Eigen::Vector3d::UnitZ());
    const SO3 tilt(q_tilt);
    const Eigen::Vector3d x_W = tilt * Eigen::Vector3d::UnitX();
    const double yaw = std::atan2(x_W.y(), x_W.x());
    const SO3 R_W_B = SO3::exp(Eigen::Vector3d(0, 0, -yaw)) * tilt;
    state_.t = still_.back().t;
    state_.T_W_B = SE3(R_W_B, Eigen::Vector3d::Zero());
    state_.v_W.setZero();
    state_.bias.gyro = st.gyro_mean;
    state_.bias.acc = (st.acc_mean.norm() - params_.gravity) * up_B;
    status_ = Status::Initialized;
    char buf[160];
    std::snprintf(buf, sizeof buf, "initialised from %.2f s of still data", nsToSeconds(stillDuration()));
    reason_ = buf;
  }

  camera::ImuNoise noise_;
  StaticInitParams params_;
  Status status_ = Status::Collecting;
  std::string reason_ = "collecting still data";
  std::vector<ImuSample> block_;
  std::vector<ImuSample> still_;
  std::size_t first_block_size_ = 0;
  bool reported_short_ = false;
  NavState state_;
};

}  // namespace efio::imu
