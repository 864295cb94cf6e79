#pragma once
// Runs an estimator over a whole Source: the loop every program and end-to-end test uses.
#include <chrono>
#include <functional>

#include "efio/core/source.hpp"
#include "efio/core/synchronizer.hpp"
#include "efio/estimator/estimator.hpp"

namespace efio::estimator {

struct RunOptions {
  /// Tick period when the source has no frames (the event windows then sync to it).
  Duration tick_period = 41'666'667;  // 24 Hz, the DAVIS frame rate
  bool tolerate_disorder = false;
  /// Called after every bundle with the time done and the whole span (s), for progress.
  std::function<void(double done, double total)> progress;
  double expected_duration = 0;  ///< s, for progress (0: unknown)
  /// Called with every output as it is produced (a live camera's poses, say).
  std::function<void(const Output&)> on_output;
  /// Keep every output and pose in the result; off for unbounded runs (outputs then reach
  /// only `on_output`).
  bool keep_outputs = true;
};

struct RunResult {
  Trajectory estimate;      ///< T_W_C per output
  Trajectory ground_truth;  ///< the source's, when it has some
  /// When each re-initialisation's gauge begins (its first output): for eval::EvalParams.
  std::vector<Timestamp> new_gauges;
  std::vector<Output> outputs;
  Stats stats;
  double wall_seconds = 0;  ///< the estimation (not the reading)
  double data_seconds = 0;  ///< span of the data processed
  DropCounts dropped;
};

template <Config C>
RunResult run(Source& source, const camera::Rig& rig, const Params<C>& params, const RunOptions& o = {}) {
  const auto& info = source.info();
  if (!info.has_imu) throw ConfigError(info.name + ": no IMU stream (mode " + C::name + " needs one)");
  if (C::use_frames && !info.has_frames) throw ConfigError(info.name + ": no standard frames (mode " + C::name + " needs them)");
  if (C::use_events && !info.has_events) throw ConfigError(info.name + ": no events (mode " + C::name + " needs them)");
  SynchronizerParams sp;
  sp.clock = info.has_frames ? SynchronizerParams::Clock::Frames : SynchronizerParams::Clock::FixedRate;
  sp.period = o.tick_period;
  sp.time_offset_cam_imu = rig.time_offset_cam_imu;
  sp.tolerate_disorder = o.tolerate_disorder;
  sp.max_imu_gap = params.max_imu_gap;
  Synchronizer sync(source, sp);
  Estimator<C> estimator(rig, params);
  RunResult r;
  double wall = 0;
  std::optional<Timestamp> first;
  Timestamp last = 0;
  auto take = [&](std::vector<Output> outs) {
    for (auto& x : outs) {
      if (x.gauge > r.new_gauges.size()) r.new_gauges.push_back(x.t);
      if (o.on_output) o.on_output(x);
      if (!o.keep_outputs) continue;
      r.estimate.push_back({x.t, x.T_W_C});
      r.outputs.push_back(std::move(x));
    }
  };
  while (auto b = sync.next()) {
    if (!first) first = b->t_prev;
    last = b->t;
    if (o.keep_outputs) r.ground_truth.insert(r.ground_truth.end(), b->ground_truth.begin(), b->ground_truth.end());
    const auto t0 = std::chrono::steady_clock::now();
    take(estimator.process(*b));
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (o.progress) o.progress(nsToSeconds(last - *first), o.expected_duration);
  }
  const auto t0 = std::chrono::steady_clock::now();
  take(estimator.finish());
  wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.stats = estimator.stats();
  r.wall_seconds = wall;
  r.data_seconds = first ? nsToSeconds(last - *first) : 0.0;
  r.dropped = sync.dropped();
  return r;
}

}  // namespace efio::estimator
