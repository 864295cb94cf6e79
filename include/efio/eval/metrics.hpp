#pragma once
// The accuracy of an estimated trajectory against ground truth, as the paper reports it
// (Table I): the estimate is aligned on a time span (default seconds 3–8 after the first
// ground-truth pose; its first 5 s when that span holds less than 1 s of it), then the
// mean position error over the whole sequence in % of the distance travelled and the
// mean yaw error in deg/m; plus the ATE RMSE and the relative errors over sub-trajectory
// lengths (KITTI style, the paper's figure 5).
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <vector>

#include "efio/core/stamped_pose.hpp"
#include "efio/eval/alignment.hpp"

namespace efio::eval {

struct EvalParams {
  Alignment alignment = Alignment::SE3;
  double align_from = 3.0, align_to = 8.0;  ///< s after the first ground-truth pose
  /// Sub-trajectory lengths for the relative error, in % of the distance travelled.
  std::vector<double> relative_lengths_percent = {10, 20, 30, 40, 50};
  /// Times at which the estimate starts a new gauge (a re-initialisation: its position and
  /// yaw are not those of the gauge before). Each gauge is aligned on its own: on its part
  /// of the alignment span, or when that is under 1 s (a gauge after the span, or a
  /// recording shorter than 4 s), on its first 5 s.
  std::vector<Timestamp> new_gauges;
};

/// An estimate paired with ground truth interpolated at its time.
struct Association {
  std::vector<Timestamp> t;
  std::vector<SE3> est, gt;
};

/// Ground truth at t, interpolated in SE(3); none outside its span or across a gap
/// longer than `max_gap`.
inline std::optional<SE3> interpolateAt(const Trajectory& gt, Timestamp t, Duration max_gap = milliseconds(100)) {
  if (gt.empty() || t < gt.front().t || t > gt.back().t) return std::nullopt;
  const auto it = std::lower_bound(gt.begin(), gt.end(), t, [](const StampedPose& p, Timestamp x) { return p.t < x; });
  if (it->t == t) return it->pose;
  const auto prev = std::prev(it);
  if (it->t - prev->t > max_gap) return std::nullopt;
  return interpolate(prev->pose, it->pose, static_cast<double>(t - prev->t) / static_cast<double>(it->t - prev->t));
}

inline Association associate(const Trajectory& gt, const Trajectory& est) {
  Association a;
  for (const auto& e : est)
    if (const auto g = interpolateAt(gt, e.t)) {
      a.t.push_back(e.t);
      a.est.push_back(e.pose);
      a.gt.push_back(*g);
    }
  return a;
}

struct RelativeError {
  double length = 0;            ///< m
  std::vector<double> errors;   ///< translation error of each sub-trajectory, in % of its length
};

struct Metrics {
  std::size_t poses = 0;                ///< associated with ground truth
  double distance = 0;                  ///< m travelled (ground truth, over the associated poses)
  double mean_position_error = 0;       ///< m
  double mean_position_error_percent = 0;
  double mean_yaw_error_deg_per_m = 0;
  double ate_rmse = 0;                  ///< m
  SimilarityTransform transform;        ///< est → gt (the first gauge's)
  std::vector<SimilarityTransform> transforms;  ///< est → gt, per gauge (EvalParams::new_gauges)
  /// Per gauge, the span its alignment used: s after the first ground-truth pose, first and
  /// last pose (a gauge of fewer than 3 poses takes the gauge before's transform and span).
  std::vector<std::array<double, 2>> aligned_on;
  std::vector<std::size_t> gauge;       ///< per pose
  std::vector<double> position_error;   ///< m, per pose
  std::vector<double> distance_at;      ///< m travelled at each pose
  std::vector<RelativeError> relative;
};

inline double yawOf(const SO3& R) {
  const Eigen::Matrix3d m = R.matrix();
  return std::atan2(m(1, 0), m(0, 0));
}

inline Metrics evaluate(const Trajectory& gt, const Trajectory& est, const EvalParams& p = {}) {
  if (gt.empty()) throw DataError("evaluate: no ground truth");
  const Association a = associate(gt, est);
  if (a.t.size() < 2) throw DataError("evaluate: fewer than 2 estimated poses fall within the ground truth");
  Metrics m;
  m.poses = a.t.size();
  // Each gauge's alignment: on its poses in the alignment span (relative to the first
  // ground-truth pose), or on its first 5 s when that span holds less than 1 s of it
  // (aligned on a few poses at the end of a short recording, the error would be noise).
  const Timestamp t0 = gt.front().t;
  std::vector<std::size_t> gauge(a.t.size(), 0);
  for (std::size_t i = 0; i < a.t.size(); ++i)
    for (const Timestamp g : p.new_gauges) gauge[i] += a.t[i] >= g;
  const std::size_t gauges = a.t.empty() ? 1 : gauge.back() + 1;
  std::vector<SimilarityTransform> transforms(gauges);
  std::vector<std::array<double, 2>> aligned_on(gauges);
  for (std::size_t k = 0; k < gauges; ++k) {
    std::vector<std::size_t> in_span, first;
    for (std::size_t i = 0; i < a.t.size(); ++i) {
      if (gauge[i] != k) continue;
      const double s = nsToSeconds(a.t[i] - t0);
      if (s >= p.align_from && s <= p.align_to) in_span.push_back(i);
      if (first.empty() || a.t[i] - a.t[first.front()] <= milliseconds(5000)) first.push_back(i);
    }
    const bool own_span = !in_span.empty() && a.t[in_span.back()] - a.t[in_span.front()] >= milliseconds(1000);
    const auto& use = own_span ? in_span : first;
    if (k > 0 && use.size() < 3) {  // too short to align: the gauge before's
      transforms[k] = transforms[k - 1];
      aligned_on[k] = aligned_on[k - 1];
      continue;
    }
    if (!use.empty()) aligned_on[k] = {nsToSeconds(a.t[use.front()] - t0), nsToSeconds(a.t[use.back()] - t0)};
    std::vector<Eigen::Vector3d> pe, pg;
    for (const std::size_t i : use) {
      pe.push_back(a.est[i].translation());
      pg.push_back(a.gt[i].translation());
    }
    transforms[k] = align(pe, pg, p.alignment);
  }
  m.transform = transforms.front();
  double sum = 0, sum2 = 0, yaw = 0;
  m.distance_at.push_back(0);
  m.transforms = transforms;
  m.aligned_on = aligned_on;
  m.gauge = gauge;
  for (std::size_t i = 0; i < a.t.size(); ++i) {
    if (i > 0) m.distance_at.push_back(m.distance_at.back() + (a.gt[i].translation() - a.gt[i - 1].translation()).norm());
    const SE3 e = transforms[gauge[i]].apply(a.est[i]);
    const double d = (e.translation() - a.gt[i].translation()).norm();
    m.position_error.push_back(d);
    sum += d;
    sum2 += d * d;
    double dy = yawOf(e.so3()) - yawOf(a.gt[i].so3());
    dy = std::remainder(dy, 2 * std::numbers::pi);
    yaw += std::abs(dy) * 180.0 / std::numbers::pi;
  }
  const double n = static_cast<double>(a.t.size());
  m.distance = m.distance_at.back();
  m.mean_position_error = sum / n;
  m.ate_rmse = std::sqrt(sum2 / n);
  m.mean_position_error_percent = m.distance > 0 ? 100.0 * m.mean_position_error / m.distance : 0.0;
  m.mean_yaw_error_deg_per_m = m.distance > 0 ? (yaw / n) / m.distance : 0.0;
  // Relative errors: from every pose, the sub-trajectory of each length.
  for (const double percent : p.relative_lengths_percent) {
    RelativeError r;
    r.length = m.distance * percent / 100.0;
    if (r.length <= 0) continue;
    std::size_t j = 0;
    for (std::size_t i = 0; i < a.t.size(); ++i) {
      j = std::max(j, i);
      while (j < a.t.size() && m.distance_at[j] - m.distance_at[i] < r.length) ++j;
      if (j == a.t.size()) break;
      if (gauge[i] != gauge[j]) continue;  // across a re-initialisation: no relative motion
      const SE3 dg = a.gt[i].inverse() * a.gt[j], de = a.est[i].inverse() * a.est[j];
      r.errors.push_back(100.0 * (dg.inverse() * de).translation().norm() / r.length);
    }
    m.relative.push_back(std::move(r));
  }
  return m;
}

}  // namespace efio::eval
