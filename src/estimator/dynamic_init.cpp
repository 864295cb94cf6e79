#include "efio/estimator/dynamic_init.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <ceres/autodiff_cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <ceres/sphere_manifold.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "efio/imu/preintegration.hpp"

namespace efio::estimator {

namespace {

using Matrix36d = Eigen::Matrix<double, 3, 6>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// Two unit vectors orthogonal to b (and to each other), as the rows of a 2×3 matrix.
Eigen::Matrix<double, 2, 3> orthogonalBasis(const Eigen::Vector3d& b) {
  const Eigen::Vector3d a = std::abs(b.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d u1 = b.cross(a).normalized();
  const Eigen::Vector3d u2 = b.cross(u1);
  Eigen::Matrix<double, 2, 3> U;
  U.row(0) = u1.transpose();
  U.row(1) = u2.transpose();
  return U;
}

// A bearing's angular error, from the point, the first frame's velocity and gravity (the
// camera centre c = A y + o), in units of its noise σ: the linear solve's refinement.
struct BearingError {
  Eigen::Vector3d b;
  Eigen::Matrix<double, 2, 3> U;  // ⊥ b
  Eigen::Matrix<double, 3, 6> A;
  Eigen::Vector3d o;
  double inv_sigma;
  template <class T>
  bool operator()(const T* X, const T* v0, const T* g, T* r) const {
    Eigen::Matrix<T, 3, 1> d;
    for (int i = 0; i < 3; ++i) {
      d[i] = X[i] - T(o[i]);
      for (int j = 0; j < 3; ++j) d[i] -= T(A(i, j)) * v0[j] + T(A(i, 3 + j)) * g[j];
    }
    const T n = d.norm();
    for (int i = 0; i < 2; ++i) r[i] = T(inv_sigma) * (T(U(i, 0)) * d[0] + T(U(i, 1)) * d[1] + T(U(i, 2)) * d[2]) / n;
    return true;
  }
};

std::string format(const char* fmt, double a, double b = 0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

}  // namespace

DynamicInitializer::DynamicInitializer(const camera::ImuNoise& noise, const SE3& T_B_C, DynamicInitParams params, imu::Bias bias)
    : noise_(noise), T_B_C_(T_B_C), p_(params), bias_(bias) {}

void DynamicInitializer::reset() {
  frames_.clear();
  imu_.clear();
  landmarks_.clear();
  status_ = Status::Collecting;
  reason_ = "collecting tracks for the dynamic initialisation";
}

DynamicInitializer::Status DynamicInitializer::addFrame(Timestamp t, std::span<const ImuSample> imu, std::vector<Bearing> bearings) {
  if (status_ == Status::Initialized) return status_;
  for (const auto& s : imu)
    if (imu_.empty() || s.t > imu_.back().t) imu_.push_back(s);
  frames_.push_back({t, std::move(bearings)});
  while (frames_.size() > 2 && nsToSeconds(t - frames_[1].t) >= p_.max_duration) frames_.pop_front();
  // The IMU from the first frame on (its boundary sample included).
  const auto first = std::find_if(imu_.begin(), imu_.end(), [&](const ImuSample& s) { return s.t >= frames_.front().t; });
  imu_.erase(imu_.begin(), first);
  const double span = nsToSeconds(t - frames_.front().t);
  if (span < p_.min_duration) {
    status_ = Status::Collecting;
    reason_ = format("collecting tracks for the dynamic initialisation (%.2f of %.2f s)", span, p_.min_duration);
    return status_;
  }
  status_ = solve() ? Status::Initialized : Status::Waiting;
  return status_;
}

std::vector<DynamicInitializer::Delta> DynamicInitializer::integrate() const {
  std::vector<Delta> deltas;
  imu::Preintegration pi(noise_, bias_);
  std::size_t i = 0;
  for (const Frame& f : frames_) {
    while (i + 1 < imu_.size() && imu_[i + 1].t <= f.t) {
      pi.integrate(imu_[i], imu_[i + 1]);
      ++i;
    }
    deltas.push_back({pi.deltaR(), pi.deltaV(), pi.deltaP(), pi.dtSeconds()});
  }
  return deltas;
}

bool DynamicInitializer::solve() {
  const std::vector<Delta> d = integrate();
  const std::size_t K = frames_.size();
  const Eigen::Matrix3d R_BC = T_B_C_.so3().matrix();
  const Eigen::Vector3d t_BC = T_B_C_.translation();
  // Per frame: the camera's rotation in W0 (the first body frame), and the camera centre
  // c_k = A_k y + o_k with y = (v0, g): the IMU's positions, up to v0 and g.
  std::vector<Eigen::Matrix3d> R_W0_C(K);
  std::vector<Matrix36d> A(K);
  std::vector<Eigen::Vector3d> o(K);
  for (std::size_t k = 0; k < K; ++k) {
    const Eigen::Matrix3d R = d[k].R.matrix();
    R_W0_C[k] = R * R_BC;
    A[k] << d[k].dt * Eigen::Matrix3d::Identity(), 0.5 * d[k].dt * d[k].dt * Eigen::Matrix3d::Identity();
    o[k] = d[k].p + R * t_BC;
  }
  // Each point's views: (frame, bearing in W0).
  std::map<std::uint64_t, std::vector<std::pair<std::size_t, Eigen::Vector3d>>> views;
  for (std::size_t k = 0; k < K; ++k)
    for (const auto& b : frames_[k].bearings) views[b.id].emplace_back(k, R_W0_C[k] * b.f.normalized());
  std::vector<std::uint64_t> points;
  for (const auto& [id, v] : views) {
    if (v.size() < p_.min_views) continue;
    const double parallax = std::acos(std::clamp(v.front().second.dot(v.back().second), -1.0, 1.0));
    if (parallax >= p_.min_parallax) points.push_back(id);
  }
  if (points.size() < p_.min_points) {
    reason_ = format("waiting for parallax: %.0f tracked points moved %.1f deg or more, ", static_cast<double>(points.size()),
                     p_.min_parallax * 180.0 / M_PI) +
              std::to_string(p_.min_points) + " are needed";
    return false;
  }
  // Excitation: without acceleration (rotation removed, the specific force is constant)
  // the scale is free, and so is the velocity.
  {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3d> f;
    imu::Preintegration pi(noise_, bias_);
    for (std::size_t i = 0; i + 1 < imu_.size() && imu_[i + 1].t <= frames_.back().t; ++i) {
      pi.integrate(imu_[i], imu_[i + 1]);
      f.push_back(pi.deltaR() * (imu_[i + 1].acc - bias_.acc));
      mean += f.back();
    }
    mean /= static_cast<double>(std::max<std::size_t>(1, f.size()));
    double var = 0;
    for (const auto& x : f) var += (x - mean).squaredNorm();
    const double excitation = std::sqrt(var / static_cast<double>(std::max<std::size_t>(1, f.size())));
    if (excitation < p_.min_excitation) {
      reason_ = format("waiting for acceleration: the specific force varies by %.2f m/s^2 (rotation removed), %.2f are needed",
                       excitation, p_.min_excitation);
      return false;
    }
  }

  // The linear system in (X_j, y), X_j eliminated; `depth` weights each view by its
  // inverse distance (so rows are angles), from the previous pass.
  Matrix6d S;
  Vector6d s;
  struct PointSystem {
    Eigen::Matrix3d H;
    Eigen::Matrix<double, 3, 6> Hy;
    Eigen::Vector3d b;
  };
  std::map<std::uint64_t, PointSystem> systems;
  std::map<std::uint64_t, Eigen::Vector3d> X;
  Vector6d y = Vector6d::Zero();
  const auto centre = [&](std::size_t k, const Vector6d& yy) -> Eigen::Vector3d { return A[k] * yy + o[k]; };
  const auto build = [&](bool weighted) {
    S.setZero();
    s.setZero();
    systems.clear();
    for (const std::uint64_t id : points) {
      PointSystem ps{Eigen::Matrix3d::Zero(), Eigen::Matrix<double, 3, 6>::Zero(), Eigen::Vector3d::Zero()};
      Matrix6d Syy = Matrix6d::Zero();
      Vector6d sy = Vector6d::Zero();
      for (const auto& [k, b] : views[id]) {
        double w = 1.0;
        if (weighted) w = 1.0 / std::max(0.05, (X[id] - centre(k, y)).norm());
        const Eigen::Matrix<double, 2, 3> JX = w * orthogonalBasis(b);
        const Eigen::Matrix<double, 2, 6> Jy = -JX * A[k];
        const Eigen::Vector2d r = JX * o[k];
        ps.H += JX.transpose() * JX;
        ps.Hy += JX.transpose() * Jy;
        ps.b += JX.transpose() * r;
        Syy += Jy.transpose() * Jy;
        sy += Jy.transpose() * r;
      }
      const Eigen::LDLT<Eigen::Matrix3d> H(ps.H);
      S += Syy - ps.Hy.transpose() * H.solve(ps.Hy);
      s += sy - ps.Hy.transpose() * H.solve(ps.b);
      systems[id] = ps;
    }
  };
  const auto triangulate = [&](const Vector6d& yy) {
    for (const auto& [id, ps] : systems) X[id] = ps.H.ldlt().solve(ps.b - ps.Hy * yy);
  };
  const auto bearingErrors = [&](std::uint64_t id, double& rms, bool& in_front) {
    double sum = 0;
    in_front = true;
    for (const auto& [k, b] : views[id]) {
      const Eigen::Vector3d ray = X[id] - centre(k, y);
      in_front = in_front && ray.dot(b) > 0;
      sum += std::pow(std::atan2(ray.cross(b).norm(), ray.dot(b)), 2);
    }
    rms = std::sqrt(sum / static_cast<double>(views[id].size()));
  };

  build(false);
  y = S.ldlt().solve(s);
  triangulate(y);
  // Second pass: angular weights, and without the points the first pass could not explain.
  {
    std::vector<std::uint64_t> kept;
    for (const std::uint64_t id : points) {
      double rms;
      bool in_front;
      bearingErrors(id, rms, in_front);
      if (in_front && rms < 3 * p_.max_rms_error) kept.push_back(id);
    }
    if (kept.size() < p_.min_points) {
      reason_ = format("waiting: only %.0f of %.0f points agree with the IMU's motion", static_cast<double>(kept.size()),
                       static_cast<double>(points.size()));
      return false;
    }
    points = std::move(kept);
  }
  for (int pass = 0; pass < 3; ++pass) {  // the weights from the previous solution
    build(true);
    y = S.ldlt().solve(s);
    triangulate(y);
  }

  const Eigen::Vector3d g = y.tail<3>();
  if (std::abs(g.norm() - p_.gravity) > p_.max_gravity_error * p_.gravity) {
    reason_ = format("waiting: gravity solves to %.2f m/s^2, not %.2f (too little parallax or acceleration)", g.norm(), p_.gravity);
    return false;
  }
  // The velocity's uncertainty from the bearings' noise: with too little acceleration the
  // scale, and so the velocity, is free.
  const Matrix6d cov = S.inverse() * (p_.bearing_sigma * p_.bearing_sigma);
  const double sigma_v = std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov.topLeftCorner<3, 3>()).eigenvalues().maxCoeff()));
  if (!std::isfinite(sigma_v) || sigma_v > p_.max_velocity_sigma) {
    reason_ = format("waiting: the velocity is not observable yet (sigma %.3f m/s > %.3f): too little acceleration", sigma_v,
                     p_.max_velocity_sigma);
    return false;
  }
  // Gravity at its known magnitude, the velocity given it; then the angular errors of
  // every bearing minimised over the points, the velocity and gravity's direction (the
  // linear solve weighs bearings by a distance known only from its previous pass, and
  // takes the noisy bearings as exact in its equations).
  Eigen::Vector3d v0, gW0 = g.normalized() * p_.gravity;
  v0 = S.topLeftCorner<3, 3>().ldlt().solve(s.head<3>() - S.topRightCorner<3, 3>() * gW0);
  y << v0, gW0;
  triangulate(y);
  {
    ceres::Problem problem;
    for (const std::uint64_t id : points)
      for (const auto& [k, b] : views[id])
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<BearingError, 2, 3, 3, 3>(
                                     new BearingError{b, orthogonalBasis(b), A[k], o[k], 1.0 / p_.bearing_sigma}),
                                 new ceres::HuberLoss(3.0), X[id].data(), v0.data(), gW0.data());
    problem.SetManifold(gW0.data(), new ceres::SphereManifold<3>());
    ceres::Solver::Options options;
    options.max_num_iterations = 10;
    options.linear_solver_type = ceres::DENSE_SCHUR;
    options.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    y << v0, gW0;
  }
  double sum = 0;
  std::size_t behind = 0;
  for (const std::uint64_t id : points) {
    double rms;
    bool in_front;
    bearingErrors(id, rms, in_front);
    sum += rms * rms;
    behind += !in_front;
  }
  const double rms = std::sqrt(sum / static_cast<double>(points.size()));
  if (rms > p_.max_rms_error || behind * 10 > points.size()) {
    reason_ = format("waiting: the solution does not explain the tracks (RMS %.4f rad, %.0f points behind the camera)", rms,
                     static_cast<double>(behind));
    return false;
  }

  // W: gravity along −z, the first body frame's heading.
  const SO3 R_W_W0(Eigen::Quaterniond::FromTwoVectors(y.tail<3>().normalized(), -Eigen::Vector3d::UnitZ()));
  const Delta& last = d.back();
  state_.t = frames_.back().t;
  state_.T_W_B = SE3(R_W_W0 * last.R, R_W_W0 * (v0 * last.dt + 0.5 * gW0 * last.dt * last.dt + last.p));
  state_.v_W = R_W_W0 * (v0 + gW0 * last.dt + last.v);
  state_.bias = bias_;
  landmarks_.clear();
  for (const std::uint64_t id : points) landmarks_[id] = R_W_W0 * X[id];
  reason_ = format("initialised in motion from %.2f s of tracks", last.dt) +
            format(" (%.0f points, speed %.2f m/s)", static_cast<double>(points.size()), state_.v_W.norm());
  return true;
}

}  // namespace efio::estimator
