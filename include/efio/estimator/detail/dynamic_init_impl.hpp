#pragma once
// The dynamic initialisation's solve (included by dynamic_init.hpp: header-only like the
// rest of the estimator, so a custom Config links efio::core alone).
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

namespace detail {

using Matrix36d = Eigen::Matrix<double, 3, 6>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// Two unit vectors orthogonal to b (and to each other), as the rows of a 2×3 matrix.
inline Eigen::Matrix<double, 2, 3> orthogonalBasis(const Eigen::Vector3d& b) {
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

// The linear solve only starts the refinement: a gravity this far off means it is no start.
inline constexpr double kLinearGravityError = 0.15;

inline std::string format(const char* fmt, double a, double b = 0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

}  // namespace detail

inline DynamicInitializer::DynamicInitializer(const camera::ImuNoise& noise, std::array<SE3, 2> T_B_C, DynamicInitParams params, imu::Bias bias)
    : noise_(noise), T_B_C_(T_B_C), p_(params), bias_(bias) {}

inline void DynamicInitializer::reset() {
  frames_.clear();
  imu_.clear();
  landmarks_.clear();
  poses_.clear();
  measured_noise_ = 0;
  status_ = Status::Collecting;
  reason_ = "collecting tracks for the dynamic initialisation";
}

inline DynamicInitializer::Status DynamicInitializer::addFrame(Timestamp t, std::span<const ImuSample> imu, std::vector<Bearing> bearings) {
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
    reason_ = detail::format("collecting tracks for the dynamic initialisation (%.2f of %.2f s)", span, p_.min_duration);
    return status_;
  }
  status_ = solve() ? Status::Initialized : Status::Waiting;
  return status_;
}

inline std::vector<DynamicInitializer::Delta> DynamicInitializer::integrate(double& excitation) const {
  std::vector<Delta> deltas;
  std::vector<Eigen::Vector3d> force;  // specific force in the first body frame
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  imu::Preintegration pi(noise_, bias_);
  std::size_t i = 0;
  for (const Frame& f : frames_) {
    while (i + 1 < imu_.size() && imu_[i + 1].t <= f.t) {
      pi.integrate(imu_[i], imu_[i + 1]);
      force.push_back(pi.deltaR() * (imu_[i + 1].acc - bias_.acc));
      mean += force.back();
      ++i;
    }
    deltas.push_back({pi.deltaR(), pi.deltaV(), pi.deltaP(), pi.dtSeconds()});
  }
  const double n = static_cast<double>(std::max<std::size_t>(1, force.size()));
  mean /= n;
  double var = 0;
  for (const auto& x : force) var += (x - mean).squaredNorm();
  excitation = std::sqrt(var / n);
  return deltas;
}

inline bool DynamicInitializer::solve() {
  double excitation = 0;
  const std::vector<Delta> d = integrate(excitation);
  const std::size_t K = frames_.size();
  // Per frame: the body's camera centre is c = A_k y + o_k with y = (v0, g) (the IMU's
  // positions, up to the first frame's velocity and gravity, in W0: the first body frame).
  std::vector<detail::Matrix36d> A(K);
  for (std::size_t k = 0; k < K; ++k)
    A[k] << d[k].dt * Eigen::Matrix3d::Identity(), 0.5 * d[k].dt * d[k].dt * Eigen::Matrix3d::Identity();
  // Each point's views: the frame, the bearing in W0, its camera centre c = A y + o (at
  // the bearing's lag before the frame: c − lag·ċ, with ċ = v0 + g T + Δv), its weight.
  struct View {
    std::size_t k;
    Eigen::Vector3d b, o;
    detail::Matrix36d A;
    double inv_sigma;
    std::size_t camera;
  };
  std::map<std::uint64_t, std::vector<View>> views;
  for (std::size_t k = 0; k < K; ++k)
    for (const auto& b : frames_[k].bearings) {
      const SE3& T_B_C = T_B_C_.at(b.camera);
      View v{k, d[k].R * (T_B_C.so3() * b.f.normalized()), d[k].p + d[k].R * T_B_C.translation(), A[k],
             1.0 / p_.bearing_sigma.at(b.camera), b.camera};
      if (b.lag != 0) {
        v.A.leftCols<3>() -= b.lag * Eigen::Matrix3d::Identity();
        v.A.rightCols<3>() -= b.lag * d[k].dt * Eigen::Matrix3d::Identity();
        v.o -= b.lag * d[k].v;
      }
      views[b.id].push_back(v);
    }
  std::vector<std::uint64_t> points;
  for (const auto& [id, v] : views) {
    if (v.size() < p_.min_views) continue;
    const double parallax = std::acos(std::clamp(v.front().b.dot(v.back().b), -1.0, 1.0));
    if (parallax >= p_.min_parallax) points.push_back(id);
  }
  // Enough points when their shares of min_points, per camera, add up to one.
  const auto perCamera = [&](const std::vector<std::uint64_t>& ids) {
    std::array<std::size_t, 2> n{};
    for (const std::uint64_t id : ids) ++n.at(views[id].front().camera);
    return n;
  };
  const auto enough = [&](const std::array<std::size_t, 2>& n) {
    double share = 0;
    for (std::size_t c = 0; c < n.size(); ++c)
      share += static_cast<double>(n[c]) / static_cast<double>(std::max<std::size_t>(1, p_.min_points[c]));
    return share >= 1.0;
  };
  if (const auto n = perCamera(points); !enough(n)) {
    // One camera's count when only it tracks; both when both do, or neither (which of
    // them the configuration has is not known here).
    std::array<bool, 2> seen{};
    for (const auto& [id, v] : views) seen.at(v.front().camera) = true;
    reason_ = detail::format("waiting for parallax: %.0f tracked points moved %.1f deg or more", static_cast<double>(points.size()),
                             p_.min_parallax * 180.0 / M_PI);
    if (seen[0] == seen[1])
      reason_ += detail::format(" (%.0f event, %.0f frame), ", static_cast<double>(n[0]), static_cast<double>(n[1])) +
                 std::to_string(p_.min_points[0]) + " event or " + std::to_string(p_.min_points[1]) +
                 " frame points (or a mix) are needed";
    else
      reason_ += ", " + std::to_string(p_.min_points[seen[1] ? 1 : 0]) + " are needed";
    return false;
  }
  // Without acceleration (rotation removed, the specific force is constant) the scale is
  // free, and so is the velocity.
  if (excitation < p_.min_excitation) {
    reason_ = detail::format("waiting for acceleration: the specific force varies by %.2f m/s^2 (rotation removed), %.2f are needed",
                             excitation, p_.min_excitation);
    return false;
  }

  // The linear system in (X_j, y), X_j eliminated; `depth` weights each view by its
  // inverse distance (so rows are angles), from the previous pass.
  detail::Matrix6d S;
  detail::Vector6d s;
  struct PointSystem {
    Eigen::Matrix3d H;
    Eigen::Matrix<double, 3, 6> Hy;
    Eigen::Vector3d b;
  };
  std::map<std::uint64_t, PointSystem> systems;
  std::map<std::uint64_t, Eigen::Vector3d> X;
  detail::Vector6d y = detail::Vector6d::Zero();
  const auto centre = [&](const View& v, const detail::Vector6d& yy) -> Eigen::Vector3d { return v.A * yy + v.o; };
  const auto build = [&](bool weighted) {
    S.setZero();
    s.setZero();
    systems.clear();
    for (const std::uint64_t id : points) {
      PointSystem ps{Eigen::Matrix3d::Zero(), Eigen::Matrix<double, 3, 6>::Zero(), Eigen::Vector3d::Zero()};
      detail::Matrix6d Syy = detail::Matrix6d::Zero();
      detail::Vector6d sy = detail::Vector6d::Zero();
      for (const View& v : views[id]) {
        double w = v.inv_sigma;  // rows in σ (weighted: of the angle; else metres)
        if (weighted) w /= std::max(0.05, (X[id] - centre(v, y)).norm());
        const Eigen::Matrix<double, 2, 3> JX = w * detail::orthogonalBasis(v.b);
        const Eigen::Matrix<double, 2, 6> Jy = -JX * v.A;
        const Eigen::Vector2d r = JX * v.o;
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
  const auto triangulate = [&](const detail::Vector6d& yy) {
    for (const auto& [id, ps] : systems) X[id] = ps.H.ldlt().solve(ps.b - ps.Hy * yy);
  };
  const auto bearingErrors = [&](std::uint64_t id, double& rms, bool& in_front) {
    double sum = 0;
    in_front = true;
    for (const View& v : views[id]) {
      const Eigen::Vector3d ray = X[id] - centre(v, y);
      in_front = in_front && ray.dot(v.b) > 0;
      sum += std::pow(v.inv_sigma * std::atan2(ray.cross(v.b).norm(), ray.dot(v.b)), 2);
    }
    rms = std::sqrt(sum / static_cast<double>(views[id].size()));
  };
  // Every point's bearing errors at the current solution.
  struct Fit {
    double point_sum = 0;  // of the points' squared RMS
    double view_sum = 0;   // of the views' squared errors
    std::size_t views = 0, behind = 0;
  };
  const auto fit = [&] {
    Fit f;
    for (const std::uint64_t id : points) {
      double rms;
      bool in_front;
      bearingErrors(id, rms, in_front);
      f.point_sum += rms * rms;
      f.view_sum += rms * rms * static_cast<double>(views[id].size());
      f.views += views[id].size();
      f.behind += !in_front;
    }
    return f;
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
      if (in_front && rms < 3 * p_.max_rms_sigmas) kept.push_back(id);
    }
    if (!enough(perCamera(kept))) {
      reason_ = detail::format("waiting: only %.0f of %.0f points agree with the IMU's motion", static_cast<double>(kept.size()),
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
  if (std::abs(g.norm() - p_.gravity) > detail::kLinearGravityError * p_.gravity) {
    reason_ = detail::format("waiting: gravity solves to %.2f m/s^2, not %.2f (too little parallax or acceleration)", g.norm(), p_.gravity);
    return false;
  }
  // The velocity's uncertainty: with too little acceleration the scale, and so the
  // velocity, is free. The bearings' noise in it is what the residuals measure per degree
  // of freedom (2 per view, less 3 per point and 6 in y), in bearing_sigma: tracks are
  // often less noisy than the σ that weighs them, and a σ too large only delays the start
  // (E+I on the suite's shapes by 0.3-0.6 s). Not below min_noise_scale σ, though.
  const Fit linear = fit();
  const double dof = 2.0 * static_cast<double>(linear.views) - 3.0 * static_cast<double>(points.size()) - 6.0;
  measured_noise_ = dof > 0 ? std::sqrt(linear.view_sum / dof) : 1.0;
  const double noise_scale = std::max(p_.min_noise_scale, measured_noise_);
  const detail::Matrix6d cov = S.inverse();  // the rows are in units of their σ
  const double sigma_v =
      noise_scale * std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov.topLeftCorner<3, 3>()).eigenvalues().maxCoeff()));
  if (!std::isfinite(sigma_v) || sigma_v > p_.max_velocity_sigma) {
    reason_ = detail::format("waiting: the velocity is not observable yet (sigma %.3f m/s > %.3f): too little acceleration", sigma_v,
                     p_.max_velocity_sigma);
    return false;
  }
  // The angular errors of every bearing minimised over the points, the velocity and
  // gravity (the linear solve weighs bearings by a distance known only from its previous
  // pass, and takes the noisy bearings as exact in its equations): first with gravity
  // free, whose magnitude must then come out right (a wrong scale shows there), then on
  // the sphere of its known magnitude.
  Eigen::Vector3d v0 = y.head<3>(), gW0 = g;
  const auto refine = [&](bool on_sphere) {
    ceres::Problem problem;
    for (const std::uint64_t id : points)
      for (const View& v : views[id])
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<detail::BearingError, 2, 3, 3, 3>(
                                     new detail::BearingError{detail::orthogonalBasis(v.b), v.A, v.o, v.inv_sigma}),
                                 new ceres::HuberLoss(3.0), X[id].data(), v0.data(), gW0.data());
    if (on_sphere) problem.SetManifold(gW0.data(), new ceres::SphereManifold<3>());
    ceres::Solver::Options options;
    options.max_num_iterations = 10;
    options.linear_solver_type = ceres::DENSE_SCHUR;
    options.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    y << v0, gW0;
  };
  refine(false);
  const double g_refined = gW0.norm();
  if (!std::isfinite(g_refined) || std::abs(g_refined - p_.gravity) > p_.max_gravity_error * p_.gravity) {
    reason_ = detail::format("waiting: gravity refines to %.2f m/s^2, not %.2f (too little parallax or acceleration)", g_refined, p_.gravity);
    return false;
  }
  gW0 *= p_.gravity / g_refined;
  refine(true);
  const Fit refined = fit();
  const double rms = std::sqrt(refined.point_sum / static_cast<double>(points.size()));
  if (rms > p_.max_rms_sigmas || refined.behind * 10 > points.size()) {
    reason_ = detail::format("waiting: the solution does not explain the tracks (RMS %.2f sigma, %.0f points behind the camera)", rms,
                     static_cast<double>(refined.behind));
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
  poses_.clear();
  for (std::size_t k = 0; k < K; ++k)
    poses_[frames_[k].t] = SE3(R_W_W0 * d[k].R, R_W_W0 * (v0 * d[k].dt + 0.5 * gW0 * d[k].dt * d[k].dt + d[k].p));
  reason_ = detail::format("initialised in motion from %.2f s of tracks", last.dt) +
            detail::format(" (%.0f points, speed %.2f m/s,", static_cast<double>(points.size()), state_.v_W.norm()) +
            detail::format(" |g| %.2f m/s^2 before it was fixed, velocity sigma %.3f m/s,", g_refined, sigma_v) +
            detail::format(" RMS %.2f sigma, excitation %.2f m/s^2,", rms, excitation) +
            detail::format(" bearing noise %.2f sigma)", measured_noise_);
  return true;
}

}  // namespace efio::estimator
