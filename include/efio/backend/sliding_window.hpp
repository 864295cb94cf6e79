#pragma once
// The sliding-window optimisation (paper section III-A, as OKVIS which the original builds
// on): the last K frames with their full state (pose T_W_B, velocity, IMU biases) linked
// by preintegrated IMU factors, plus M older keyframes that keep only their pose; landmarks
// observed by either sensor with robust reprojection factors weighted per sensor; a strong
// zero-velocity prior when the sensor is still (the paper's no-motion prior), and a robust
// position-hold prior when it barely moves (a hover: no parallax, so no landmarks, and the
// IMU alone would drift).
//
// Leaving the window: when a frame falls out of the last K, its speed and biases (and its
// pose, unless it is a keyframe) are marginalised with the IMU factor to the next frame
// into a linear prior (Schur complement, marginalization.hpp); the visual observations of
// a dropped non-keyframe are dropped, as OKVIS does, so the prior stays small and dense
// (15 + 6 M dimensions) and never touches landmarks. The oldest keyframe beyond M leaves
// the same way. The gauge (the 4 unobservable directions of VIO: position and yaw) is held
// by a prior on the first pose, which marginalisation carries forward.
#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <vector>

#include <ceres/loss_function.h>
#include <ceres/ordered_groups.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include "efio/backend/backend.hpp"
#include "efio/backend/factors.hpp"
#include "efio/backend/marginalization.hpp"
#include "efio/camera/rig.hpp"
#include "efio/imu/propagation.hpp"

namespace efio::backend {

struct SlidingWindowParams {
  std::size_t frames = 3;     ///< K: the most recent frames, with velocity and biases
  std::size_t keyframes = 5;  ///< M: older keyframes kept (pose only)
  /// Reprojection σ per sensor (0 events, 1 frames), px: the motion-compensated event frames
  /// localise corners less well than the frames (on the simulated sequences 1.5 beat 1.0 and 2.0).
  std::array<double, 2> sigma_px = {1.5, 1.0};
  double huber = 2.0;                  ///< robust loss threshold, in σ units
  double reject = 6.0;                 ///< σ; observations further off after optimising are dropped
  double zero_velocity_sigma = 1e-3;   ///< m/s, the no-motion prior
  /// m, how far a barely moving body strays from its hold position (MotionHint::hold);
  /// under a Cauchy loss of that scale, so a mistaken hold costs little.
  double hold_sigma = 5e-3;
  double gauge_sigma = 1e-4;           ///< the first pose's position (m) and yaw (rad)
  /// The first frame's biases are known this well (static initialisation measures the
  /// gyro bias; the accelerometer bias is only bounded): without it, biases drift along
  /// the directions the IMU alone cannot observe.
  double initial_gyro_bias_sigma = 2e-3;  ///< rad/s
  double initial_acc_bias_sigma = 0.1;    ///< m/s²
  std::size_t min_observations = 2;    ///< a landmark enters the problem when seen this often
  /// Marginalise the landmarks of every frame that leaves (VINS-Mono-like, keeps all the
  /// visual information as relative-pose constraints); otherwise only those of keyframes,
  /// and a non-keyframe's observations are dropped (OKVIS-like).
  bool marginalize_landmarks_of_every_frame = false;
  /// Each sensor's latency (s): where its tracks show a feature, it was that long before
  /// the frame's time. An event frame places an edge where the log intensity crossed the
  /// contrast threshold, after the edge passed part of the pixel, so the event tracks lag
  /// (on efio_sim's scenes about 1.4 ms, 0.4 px); a sensor's clock may be offset too. Each
  /// observation is moved along its track's image velocity by the latency, and after every
  /// optimisation the latency moves by `latency_gain` of the one its residuals along the
  /// velocity point to (the window absorbs part of it, but not the fixed point), within
  /// [`min_latency`, `max_latency`]: an event frame shows an edge after it passed, never
  /// before, and in straight motion, where a lag looks like a position offset, the
  /// estimate wandered to −7 ms without the lower bound. Off for the frames: their tracks
  /// showed no lag (0.005 px), and estimated from a few frame tracks the latency wandered
  /// by ±1 ms (F+I on efio_sim's shapes 0.33 → 0.55 %).
  std::array<bool, 2> estimate_latency = {true, false};
  double latency_gain = 0.1;
  double min_latency = 0.0;  ///< s; below zero for a sensor whose clock may lead
  double max_latency = 0.01;
  std::array<double, 2> initial_latency = {0.0, 0.0};
  int max_iterations = 4;  ///< Ceres iterations per frame (6: as accurate, 1.5x slower)
  /// Ceres' first trust region (Levenberg-Marquardt damping 1/radius of each column's
  /// curvature). Ceres' own 1e4 damps the window's weakly observed directions, so each
  /// frame's solve moves along them by a fraction (its third and fourth iterations still
  /// lower the cost by 6e-4 each); at 1e12 the steps are Gauss-Newton's and those lower
  /// it by 1e-5, but the damping steadies the window after a hover (hover-move 1.5 ->
  /// 2.6 cm with 1e12 and 3 iterations: docs/results.md), so it stays at 1e4.
  double initial_trust_region = 1e4;
  double max_solver_time = 0.2;        ///< s per optimisation
  Eigen::Vector3d gravity = imu::gravityWorld();
};

class CeresSlidingWindow {
 public:
  using Params = SlidingWindowParams;
  using FrameId = std::size_t;
  using LandmarkId = std::uint64_t;

  CeresSlidingWindow(const camera::Rig& rig, SlidingWindowParams params = {}) : rig_(rig), p_(params), latency_(p_.initial_latency) {
    if (p_.frames < 2) throw ConfigError("backend: frames (K) must be at least 2");
    if (!(p_.min_latency <= p_.max_latency)) throw ConfigError("backend: min_latency must not exceed max_latency");
  }

  /// Adds a frame with its initial state; `imu` is the preintegration from the previous
  /// frame added (absent for the first). `hint.still` adds the zero-velocity prior,
  /// `hint.hold` the position-hold prior.
  void addFrame(FrameId id, const imu::NavState& initial, std::optional<imu::Preintegration> imu, bool keyframe,
                const MotionHint& hint = {}) {
    auto owned = std::make_unique<Frame>();
    Frame& f = *owned;
    f.id = id;
    f.t = initial.t;
    toBlock(initial.T_W_B, f.pose.data());
    f.speed = {initial.v_W.x(), initial.v_W.y(), initial.v_W.z(), initial.bias.gyro.x(), initial.bias.gyro.y(),
               initial.bias.gyro.z(), initial.bias.acc.x(), initial.bias.acc.y(), initial.bias.acc.z()};
    f.keyframe = keyframe;
    f.still = hint.still;
    f.hold = hint.hold;
    f.gauge = frames_.empty() && !prior_;
    f.gauge_pose = initial.T_W_B;
    f.gauge_speed = f.speed;
    // The IMU links it to the frame before only if that one still has its speed block.
    if (imu && !frames_.empty() && frames_.back()->inertial) f.imu = std::move(imu);
    frames_.push_back(std::move(owned));
    slide();
  }

  /// Makes a frame still among the last K a keyframe: when it leaves them, its pose and
  /// its observations stay in the window (KeyframeSelector::keepPrevious says when).
  void keepAsKeyframe(FrameId id) {
    if (Frame* f = find(id); f && f->inertial) f->keyframe = true;
  }

  /// An observation of a landmark in a frame of the window by sensor 0 (events) or 1
  /// (frames); `velocity`: the track's image velocity there (px/s, zero if unknown), along
  /// which the sensor's latency moves it. Observations of frames not in the window are ignored.
  void addObservation(FrameId frame, int sensor, LandmarkId landmark, const Eigen::Vector2d& px,
                      const Eigen::Vector2d& velocity = Eigen::Vector2d::Zero()) {
    if (!find(frame)) return;
    const auto r = retired_.find(landmark);
    if (r != retired_.end() && frame <= r->second) return;  // already inside the prior
    observations_.push_back({frame, sensor, landmark, px, velocity});
  }
  /// A sensor's latency as estimated so far (s; see SlidingWindowParams::estimate_latency).
  double latency(int sensor) const { return latency_.at(static_cast<std::size_t>(sensor)); }
  /// The initial position of a landmark (e.g. from the frontend's triangulation); a
  /// landmark the window already estimates keeps its estimate.
  void setLandmark(LandmarkId id, const Eigen::Vector3d& p_W) {
    if (!landmarks_.count(id) && p_W.allFinite()) landmarks_[id] = {p_W.x(), p_W.y(), p_W.z()};
  }
  bool hasLandmark(LandmarkId id) const { return landmarks_.count(id) > 0; }
  /// Scales a sensor's reprojection σ from now on (its tracks are trusted less); 1: as
  /// in the parameters.
  void setSigmaScale(int sensor, double scale) { sigma_scale_.at(static_cast<std::size_t>(sensor)) = std::max(scale, 1e-3); }

  /// Optimises the window. Reprojection residuals above
  /// `params.reject` σ after the optimisation remove the observation (an outlier the Huber loss only
  /// down-weighted).
  OptimizationReport optimize() {
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    std::vector<std::unique_ptr<ceres::CostFunction>> costs;
    for (auto& f : frames_) {
      problem.AddParameterBlock(f->pose.data(), 7, &pose_manifold_);
      if (f->inertial) problem.AddParameterBlock(f->speed.data(), 9);
    }
    std::optional<ceres::ResidualBlockId> newest_imu;
    for (auto& factor : inertialFactors()) {
      costs.emplace_back(const_cast<ceres::CostFunction*>(factor.cost));
      const auto id = problem.AddResidualBlock(costs.back().get(), nullptr, factor.blocks);
      if (factor.blocks.size() == 4 && factor.blocks[2] == frames_.back()->pose.data()) newest_imu = id;
    }
    if (prior_) problem.AddResidualBlock(prior_.get(), nullptr, prior_->blocks());
    ceres::CauchyLoss cauchy(1.0);
    for (auto& f : frames_)
      if (f->hold) {
        costs.emplace_back(holdFactor(*f, 1.0));
        problem.AddResidualBlock(costs.back().get(), &cauchy, f->pose.data());
      }
    ceres::HuberLoss huber(p_.huber);
    const std::map<LandmarkId, std::size_t> seen = observationCounts();
    // The landmarks are solved in one buffer, in id order: Ceres orders the blocks of an
    // elimination group by their address, and the map's nodes lie wherever the heap put
    // them, so two estimators in one process would round differently.
    std::map<LandmarkId, std::size_t> slot;
    for (const auto& [id, n] : seen)
      if (n >= p_.min_observations && landmarks_.count(id)) slot.emplace(id, slot.size());
    std::vector<double> solved(3 * slot.size());
    for (const auto& [id, k] : slot) std::copy_n(landmarks_.at(id).data(), 3, &solved[3 * k]);
    std::vector<std::pair<std::size_t, ceres::ResidualBlockId>> visual;
    for (std::size_t i = 0; i < observations_.size(); ++i) {
      const Obs& o = observations_[i];
      const auto k = slot.find(o.landmark);
      if (k == slot.end()) continue;
      costs.emplace_back(reprojection(o));
      visual.emplace_back(i, problem.AddResidualBlock(costs.back().get(), &huber, find(o.frame)->pose.data(), &solved[3 * k->second]));
    }
    ceres::Solver::Options options;
    options.max_num_iterations = p_.max_iterations;
    options.max_solver_time_in_seconds = p_.max_solver_time;
    options.linear_solver_type = ceres::DENSE_SCHUR;
    // Landmarks first: Ceres' own choice eliminates blocks of mixed sizes and falls back
    // to its dynamic-size Schur eliminator; with this order it runs the fixed <2,3,6> one.
    // The frames' blocks follow in time order, one group each (within a group Ceres
    // would order them by address).
    if (!visual.empty()) {
      auto order = std::make_shared<ceres::ParameterBlockOrdering>();
      for (std::size_t k = 0; k < slot.size(); ++k) order->AddElementToGroup(&solved[3 * k], 0);
      int group = 1;
      for (auto& f : frames_) {
        order->AddElementToGroup(f->pose.data(), group++);
        if (f->inertial) order->AddElementToGroup(f->speed.data(), group++);
      }
      options.linear_solver_ordering = order;
    }
    options.initial_trust_region_radius = p_.initial_trust_region;
    options.num_threads = 1;  // deterministic
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    OptimizationReport report{summary.IsSolutionUsable(), summary.iterations.empty() ? 0 : static_cast<int>(summary.iterations.size()) - 1,
                              summary.final_cost, visual.size()};
    // Outliers: observations still far off after the optimisation.
    std::vector<bool> outlier(observations_.size(), false);
    std::array<double, 2> sum_sq{}, along{}, speed_sq{};
    std::array<std::size_t, 2> moving{};
    for (const auto& [i, id] : visual) {
      double cost = 0;  // without the loss: half the squared error in σ units
      Eigen::Vector2d r;
      problem.EvaluateResidualBlock(id, false, &cost, r.data(), nullptr);
      const auto sensor = static_cast<std::size_t>(observations_[i].sensor);
      outlier[i] = r.squaredNorm() > p_.reject * p_.reject;
      ++report.residuals[sensor];
      if (outlier[i]) {
        ++report.outliers[sensor];
      } else {
        sum_sq[sensor] += r.squaredNorm() * sigma(sensor) * sigma(sensor);
        if (observations_[i].frame == frames_.back()->id) ++report.newest[sensor];
        const Eigen::Vector2d& v = observations_[i].velocity;
        along[sensor] += sigma(sensor) * r.dot(v);
        speed_sq[sensor] += v.squaredNorm();
        moving[sensor] += v.squaredNorm() > 0;
      }
    }
    // The latency the residuals point to: r ≈ (latency − lag)·v along each velocity.
    for (std::size_t s = 0; s < 2; ++s)
      if (p_.estimate_latency[s] && moving[s] >= kMinLatencyObservations)
        latency_[s] = std::clamp(latency_[s] - p_.latency_gain * along[s] / speed_sq[s], p_.min_latency, p_.max_latency);
    report.latency = latency_;
    for (std::size_t s = 0; s < 2; ++s)
      if (const std::size_t kept = report.residuals[s] - report.outliers[s]) report.rms_px[s] = std::sqrt(sum_sq[s] / static_cast<double>(kept));
    if (newest_imu) {
      Eigen::Matrix<double, 15, 1> r;
      double cost = 0;
      problem.EvaluateResidualBlock(*newest_imu, false, &cost, r.data(), nullptr);
      report.imu_chi2 = r.squaredNorm();
    }
    for (const auto& [id, k] : slot) std::copy_n(&solved[3 * k], 3, landmarks_.at(id).data());
    std::size_t k = 0;
    std::erase_if(observations_, [&](const Obs&) { return outlier[k++]; });
    return report;
  }

  std::optional<imu::NavState> state(FrameId id) const {
    const Frame* f = find(id);
    if (!f) return std::nullopt;
    imu::NavState s;
    s.t = f->t;
    s.T_W_B = fromBlock(f->pose.data());
    s.v_W = Eigen::Vector3d(f->speed[0], f->speed[1], f->speed[2]);
    s.bias.gyro = Eigen::Vector3d(f->speed[3], f->speed[4], f->speed[5]);
    s.bias.acc = Eigen::Vector3d(f->speed[6], f->speed[7], f->speed[8]);
    return s;
  }
  std::optional<Eigen::Vector3d> landmark(LandmarkId id) const {
    const auto l = landmarks_.find(id);
    if (l == landmarks_.end()) return std::nullopt;
    return Eigen::Vector3d(l->second[0], l->second[1], l->second[2]);
  }
  /// The landmarks the optimisation estimates (seen often enough), with their positions.
  std::vector<std::pair<LandmarkId, Eigen::Vector3d>> landmarks() const {
    std::vector<std::pair<LandmarkId, Eigen::Vector3d>> out;
    const auto seen = observationCounts();
    for (const auto& [id, l] : landmarks_) {
      const auto s = seen.find(id);
      if (s != seen.end() && s->second >= p_.min_observations) out.emplace_back(id, Eigen::Vector3d(l[0], l[1], l[2]));
    }
    return out;
  }
  std::vector<FrameId> frameIds() const {
    std::vector<FrameId> ids;
    for (const auto& f : frames_) ids.push_back(f->id);
    return ids;
  }
  std::size_t landmarkCount() const { return landmarks_.size(); }
  std::size_t observationCount() const { return observations_.size(); }
  std::size_t priorSize() const { return prior_ ? static_cast<std::size_t>(prior_->num_residuals()) : 0; }

 private:
  struct Frame {
    FrameId id = 0;
    Timestamp t = 0;
    std::array<double, 7> pose{};
    std::array<double, 9> speed{};
    std::optional<imu::Preintegration> imu;  // from the frame before it in the window
    bool inertial = true;  // among the last K: has its speed block
    bool keyframe = false, still = false;
    std::optional<Eigen::Vector3d> hold;
    bool gauge = false;  // the first frame: position, yaw and biases held at gauge_pose/_speed
    SE3 gauge_pose;
    std::array<double, 9> gauge_speed{};
  };
  struct Obs {
    FrameId frame;
    int sensor;
    LandmarkId landmark;
    Eigen::Vector2d px;
    Eigen::Vector2d velocity;  // px/s
  };
  static constexpr std::size_t kMinLatencyObservations = 20;

  // The hold prior of a frame, its residuals scaled by `weight`.
  ceres::CostFunction* holdFactor(const Frame& f, double weight) const {
    return new ceres::AutoDiffCostFunction<HoldPositionPrior, 3, 7>(new HoldPositionPrior{*f.hold, weight / p_.hold_sigma});
  }
  // For the marginalisation, the hold prior linearised with its Cauchy weight at the
  // current estimate (iteratively reweighted least squares): a hold the optimisation
  // rejected leaves almost nothing in the prior.
  ceres::CostFunction* weightedHoldFactor(const Frame& f) const {
    const double s = ((fromBlock(f.pose.data()).translation() - *f.hold) / p_.hold_sigma).squaredNorm();
    return holdFactor(f, std::sqrt(1.0 / (1.0 + s)));
  }

  ceres::CostFunction* reprojection(const Obs& o) const {
    const auto sensor = static_cast<std::size_t>(o.sensor);
    const auto& cam = rig_.camera(sensor);
    return ReprojectionFactor::create(cam.camera, cam.T_B_C, o.px + latency_[sensor] * o.velocity, sigma(sensor));
  }
  double sigma(std::size_t sensor) const { return p_.sigma_px[sensor] * sigma_scale_[sensor]; }

  std::map<LandmarkId, std::size_t> observationCounts() const {
    std::map<LandmarkId, std::size_t> n;
    for (const auto& o : observations_) ++n[o.landmark];
    return n;
  }

  Frame* find(FrameId id) {
    for (auto& f : frames_)
      if (f->id == id) return f.get();
    return nullptr;
  }
  const Frame* find(FrameId id) const {
    for (const auto& f : frames_)
      if (f->id == id) return f.get();
    return nullptr;
  }

  // The IMU factors, zero-velocity priors and gauge prior of the window (or only those
  // touching frame `only`), with the blocks they touch (the cost functions are new: the
  // caller owns them).
  std::vector<LinearizedFactor> inertialFactors(const Frame* only = nullptr) {
    std::vector<LinearizedFactor> out;
    for (std::size_t k = 0; k < frames_.size(); ++k) {
      Frame& b = *frames_[k];
      if (k > 0 && b.imu && (!only || only == frames_[k - 1].get() || only == &b)) {
        Frame& a = *frames_[k - 1];
        out.push_back({ImuFactor::create(*b.imu, rig_.imu, p_.gravity), {a.pose.data(), a.speed.data(), b.pose.data(), b.speed.data()}});
      }
      if (only && only != &b) continue;
      if (b.still && b.inertial)
        out.push_back({new ceres::AutoDiffCostFunction<ZeroVelocityPrior, 3, 9>(new ZeroVelocityPrior{1.0 / p_.zero_velocity_sigma}),
                       {b.speed.data()}});
      if (b.gauge && b.inertial) {
        BiasPrior prior;
        for (int i = 0; i < 6; ++i) {
          prior.b0[i] = b.gauge_speed[static_cast<std::size_t>(3 + i)];
          prior.inv_sigma[i] = 1.0 / (i < 3 ? p_.initial_gyro_bias_sigma : p_.initial_acc_bias_sigma);
        }
        out.push_back({new ceres::AutoDiffCostFunction<BiasPrior, 6, 9>(new BiasPrior(prior)), {b.speed.data()}});
      }
      if (b.gauge) {
        const SE3& T = b.gauge_pose;
        out.push_back({new ceres::AutoDiffCostFunction<GaugePrior, 4, 7>(
                           new GaugePrior{T.quaternion(), T.translation(), 1.0 / p_.gauge_sigma}),
                       {b.pose.data()}});
      }
    }
    return out;
  }

  // Keeps the last K frames with their speed, then at most M keyframes before them.
  void slide() {
    while (true) {
      std::size_t inertial = 0;
      for (const auto& f : frames_) inertial += f->inertial;
      if (inertial <= p_.frames) break;
      const auto oldest = std::find_if(frames_.begin(), frames_.end(), [](const auto& f) { return f->inertial; });
      Frame* f = oldest->get();
      std::vector<LinearizedFactor> factors = inertialFactors(f);
      if (f->hold) factors.push_back({weightedHoldFactor(*f), {f->pose.data()}});
      std::set<double*> drop = {f->speed.data()};
      const bool leaves = !f->keyframe;
      if (leaves) drop.insert(f->pose.data());
      std::set<LandmarkId> with;
      if (leaves && p_.marginalize_landmarks_of_every_frame) with = landmarksSeenBy(f->id);
      marginalize(std::move(factors), drop, with);
      const auto next = std::next(oldest);
      if (next != frames_.end()) (*next)->imu.reset();  // now inside the prior
      f->inertial = f->still = f->gauge = false;
      f->hold.reset();
      if (leaves) remove(std::find_if(frames_.begin(), frames_.end(), [f](const auto& x) { return x.get() == f; }));
    }
    while (true) {
      std::size_t keyframes = 0;
      for (const auto& f : frames_) keyframes += !f->inertial;
      if (keyframes <= p_.keyframes) break;
      marginalize({}, {frames_.front()->pose.data()}, landmarksSeenBy(frames_.front()->id));
      remove(frames_.begin());
    }
    // Landmarks nobody observes any more are forgotten (none is in the prior).
    const auto seen = observationCounts();
    std::erase_if(landmarks_, [&](const auto& kv) { return !seen.count(kv.first); });
    std::erase_if(retired_, [&](const auto& kv) { return kv.second < frames_.front()->id; });
  }

  std::set<LandmarkId> landmarksSeenBy(FrameId id) const {
    std::set<LandmarkId> out;
    for (const auto& o : observations_)
      if (o.frame == id && landmarks_.count(o.landmark)) out.insert(o.landmark);
    return out;
  }

  void remove(std::deque<std::unique_ptr<Frame>>::iterator it) {
    const FrameId gone = (*it)->id;
    frames_.erase(it);
    std::erase_if(observations_, [gone](const Obs& o) { return o.frame == gone; });
  }

  // The new prior from `factors` plus the current prior, with the blocks `drop` eliminated,
  // and the landmarks `with` marginalised with all their observations: they leave the
  // window (observations of them in frames up to the newest are not taken again).
  void marginalize(std::vector<LinearizedFactor> factors, const std::set<double*>& drop, const std::set<LandmarkId>& with = {}) {
    std::vector<std::unique_ptr<ceres::CostFunction>> owned;
    for (const auto& x : factors) owned.emplace_back(const_cast<ceres::CostFunction*>(x.cost));
    const auto counts = observationCounts();
    std::set<double*> local;
    for (const LandmarkId id : with) {
      if (counts.at(id) < p_.min_observations) continue;  // not in the problem: nothing to keep
      double* l = landmarks_.at(id).data();
      local.insert(l);
      for (const auto& o : observations_)
        if (o.landmark == id) {
          owned.emplace_back(reprojection(o));
          factors.push_back({owned.back().get(), {find(o.frame)->pose.data(), l}});
        }
    }
    if (prior_) factors.push_back({prior_.get(), prior_->blocks()});
    std::vector<double*> blocks;
    for (const auto& x : factors)
      for (double* b : x.blocks)
        if (std::find(blocks.begin(), blocks.end(), b) == blocks.end()) blocks.push_back(b);
    std::vector<int> sizes;
    std::vector<const ceres::Manifold*> manifolds;
    std::vector<bool> dropped, is_local;
    bool keeps_something = false;
    for (double* b : blocks) {
      const bool pose = isPose(b), landmark = local.count(b) > 0;
      sizes.push_back(pose ? 7 : landmark ? 3 : 9);
      manifolds.push_back(pose ? &pose_manifold_ : nullptr);
      dropped.push_back(drop.count(b) > 0 || landmark);
      is_local.push_back(landmark);
      keeps_something = keeps_something || !dropped.back();
    }
    if (!factors.empty())
      prior_.reset(keeps_something ? new MarginalizationPrior(factors, blocks, sizes, manifolds, dropped, is_local) : nullptr);
    const FrameId newest = frames_.back()->id;
    for (const LandmarkId id : with) {
      landmarks_.erase(id);
      retired_[id] = newest;
      std::erase_if(observations_, [id](const Obs& o) { return o.landmark == id; });
    }
  }

  bool isPose(const double* b) const {
    return std::any_of(frames_.begin(), frames_.end(), [b](const auto& f) { return f->pose.data() == b; });
  }

  camera::Rig rig_;
  SlidingWindowParams p_;
  PoseManifold pose_manifold_;
  std::deque<std::unique_ptr<Frame>> frames_;  // stable addresses: the prior points into them
  std::unique_ptr<MarginalizationPrior> prior_;
  std::vector<Obs> observations_;
  std::map<LandmarkId, std::array<double, 3>> landmarks_;
  std::map<LandmarkId, FrameId> retired_;  // marginalised, with the newest frame at the time
  std::array<double, 2> sigma_scale_{1.0, 1.0};
  std::array<double, 2> latency_{};  // s, per sensor
};

static_assert(Backend<CeresSlidingWindow>);

}  // namespace efio::backend
