// The three shipped estimators end to end on a short simulated sequence with exact ground
// truth (5 s of the poster, hand-held 6-DoF motion after 1.5 s still), with the paper's
// metric. docs/results.md has the full 15 s table; these thresholds hold with margin.
#include "efio/estimator/run.hpp"
#undef CHECK  // glog's CHECK, from Ceres

#include <catch2/catch.hpp>

#include "efio/core/memory_source.hpp"
#include "efio/eval/metrics.hpp"
#include "efio/plugins/ecd/ecd_source.hpp"
#include "efio/plugins/ecd/ecd_writer.hpp"
#include "efio/plugins/sim/simulator.hpp"
#include "../test_helpers.hpp"
#include "recorded.hpp"

using namespace efio;
using test::Recorded;
using test::runOn;

namespace {

Recorded simulate(sim::MotionKind kind, double duration) {
  sim::SimParams p;
  p.trajectory.kind = kind;
  p.trajectory.duration = duration;
  return test::simulate(p);
}

const Recorded& sequence() {
  static const Recorded r = simulate(sim::MotionKind::SixDof, 5.0);
  return r;
}

// How far the estimate moved from its first pose, against how far the truth did (the
// first orientations aligned): the drift of a hover, without an alignment that ~2 mm of
// motion could not determine.
double worstDrift(const estimator::RunResult& r) {
  const StampedPose& first = r.estimate.front();
  const auto gt0 = eval::interpolateAt(r.ground_truth, first.t);
  REQUIRE(gt0);
  const SO3 R_est_gt = first.pose.so3() * gt0->so3().inverse();
  double worst = 0;
  std::size_t compared = 0;
  for (const auto& e : r.estimate) {
    const auto gt = eval::interpolateAt(r.ground_truth, e.t);
    if (!gt) continue;  // past the end of the ground truth
    ++compared;
    const Eigen::Vector3d moved = e.pose.translation() - first.pose.translation();
    const Eigen::Vector3d truth = R_est_gt * (gt->translation() - gt0->translation());
    worst = std::max(worst, (moved - truth).norm());
  }
  CHECK(compared + 2 >= r.estimate.size());
  return worst;
}

// The same poses at the same times, bit for bit.
void requireSameEstimates(const estimator::RunResult& a, const estimator::RunResult& b) {
  REQUIRE(a.estimate.size() == b.estimate.size());
  for (std::size_t i = 0; i < a.estimate.size(); ++i) {
    REQUIRE(a.estimate[i].t == b.estimate[i].t);
    REQUIRE(a.estimate[i].pose.translation() == b.estimate[i].pose.translation());
    REQUIRE(a.estimate[i].pose.quaternion().coeffs() == b.estimate[i].pose.quaternion().coeffs());
  }
}

template <class C>
eval::Metrics accuracy(const estimator::RunResult& r) {
  for (const auto& o : r.outputs) {
    REQUIRE(o.T_W_C.translation().allFinite());
    REQUIRE(o.T_W_C.quaternion().coeffs().allFinite());
  }
  const auto m = eval::evaluate(r.ground_truth, r.estimate);
  INFO(C::name << ": mean position error " << m.mean_position_error_percent << " % of " << m.distance << " m, yaw "
               << m.mean_yaw_error_deg_per_m << " deg/m, " << r.stats.reinitializations << " resets");
  CHECK(r.stats.reinitializations == 0);
  CHECK(m.poses > 80);  // every frame after the 1 s static initialisation
  return m;
}

}  // namespace

TEST_CASE("events, frames and IMU track the simulated poster within 0.6 percent", "[e2e][estimator]") {
  const auto m = accuracy<estimator::EventsFramesImu>(runOn<estimator::EventsFramesImu>(sequence()));
  CHECK(m.mean_position_error_percent < 0.6);
}

TEST_CASE("events and IMU track the simulated poster within 1.2 percent", "[e2e][estimator]") {
  const auto m = accuracy<estimator::EventsImu>(runOn<estimator::EventsImu>(sequence()));
  CHECK(m.mean_position_error_percent < 1.2);
}

TEST_CASE("frames and IMU track the simulated poster within 0.6 percent", "[e2e][estimator]") {
  const auto m = accuracy<estimator::FramesImu>(runOn<estimator::FramesImu>(sequence()));
  CHECK(m.mean_position_error_percent < 0.6);
}

TEST_CASE("the single-threaded estimator is bit-identical run to run", "[e2e][estimator]") {
  const auto a = runOn<estimator::FramesImu>(sequence()), b = runOn<estimator::FramesImu>(sequence());
  requireSameEstimates(a, b);
}

TEST_CASE("with the frontends side by side the estimate is the single thread's, bit for bit", "[e2e][estimator]") {
  estimator::Params<estimator::EventsFramesImu> p;
  p.parallel_frontends = true;
  const auto a = runOn<estimator::EventsFramesImu>(sequence()), b = runOn<estimator::EventsFramesImu>(sequence(), p);
  REQUIRE(a.estimate.size() > 80);
  requireSameEstimates(a, b);
}

// efio_run reads of a recording only what the mode uses: frames + IMU skip the events,
// events + IMU the frames' images (their timestamps stay: they are its clock).
TEST_CASE("a mode's estimate is the same without reading what the mode does not use", "[e2e][estimator][ecd]") {
  const auto dir = test::scratchDir("e2e-partial-reading");
  {
    ecd::EcdWriter w(dir);
    w.write(sequence().all);
    w.close();
  }
  const auto runEcd = [&]<class C>(const ecd::EcdOptions& o) {
    ecd::EcdSource source(dir, o);
    return estimator::run<C>(source, sequence().rig, {});
  };
  ecd::EcdOptions no_events, no_images;
  no_events.read_events = false;
  no_images.decode_frames = false;
  const auto fi = runEcd.template operator()<estimator::FramesImu>({});
  REQUIRE(fi.estimate.size() > 80);
  requireSameEstimates(fi, runEcd.template operator()<estimator::FramesImu>(no_events));
  const auto ei = runEcd.template operator()<estimator::EventsImu>({});
  REQUIRE(ei.estimate.size() > 80);
  requireSameEstimates(ei, runEcd.template operator()<estimator::EventsImu>(no_images));
}

// The frontend then tracks frame k+1 before frame k is optimised (one frame of lag in its
// poses and landmarks): measured 0.65 % against 0.43 % single-threaded.
TEST_CASE("with the backend on its own thread every frame still gets an estimate within 1 percent", "[e2e][estimator]") {
  estimator::Params<estimator::EventsFramesImu> p;
  p.backend_thread = true;
  const auto threaded = runOn<estimator::EventsFramesImu>(sequence(), p);
  const auto m = accuracy<estimator::EventsFramesImu>(threaded);
  CHECK(m.mean_position_error_percent < 1.0);
  CHECK(threaded.outputs.size() == runOn<estimator::FramesImu>(sequence()).outputs.size());
}

// No parallax, so no landmarks: without the hold prior the IMU alone drifted 27 cm in
// 12 s (events, frames and IMU). Measured with it: 2.5 mm.
TEST_CASE("a hovering camera drifts less than 1 cm in 10 s with events, frames and IMU", "[e2e][estimator]") {
  const Recorded hover = simulate(sim::MotionKind::Hover, 10.0);
  const auto r = runOn<estimator::EventsFramesImu>(hover);
  REQUIRE(r.estimate.size() > 150);
  CHECK(r.stats.reinitializations == 0);
  const double drift = worstDrift(r);
  INFO("worst drift " << drift * 1e3 << " mm");
  CHECK(drift < 0.01);
  const auto held = std::count_if(r.outputs.begin(), r.outputs.end(), [](const auto& o) { return o.hold; });
  CHECK(held > static_cast<std::ptrdiff_t>(r.outputs.size() / 2));
}
