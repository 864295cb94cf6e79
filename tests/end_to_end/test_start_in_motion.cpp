// Starts in motion: the suite's moving-start sequences (the first 40 % of a hand-held 6-DoF
// sequence dropped, so the data begins at full speed). Every mode must initialise within a
// second of data and then track as it does from a still start; a start without parallax
// (a hover) must wait and say why, never initialise wrongly.
#include "efio/estimator/run.hpp"
#undef CHECK  // glog's CHECK, from Ceres

#include <catch2/catch.hpp>

#include "efio/core/memory_source.hpp"
#include "efio/core/slice_source.hpp"
#include "efio/eval/metrics.hpp"
#include "efio/plugins/sim/suite.hpp"
#include "recorded.hpp"

using namespace efio;
using test::Recorded;
using test::simulate;

namespace {

template <class C>
estimator::RunResult runFrom(const Recorded& r, double start, const estimator::Params<C>& params = {}) {
  SliceSource source(std::make_unique<MemorySource>(r.info, r.all), start);
  return estimator::run<C>(source, r.rig, params);
}

template <class C>
void initialisesAndTracks(const Recorded& r, double start, double max_percent, const estimator::Params<C>& params = {}) {
  const auto run = runFrom<C>(r, start, params);
  INFO(C::name << ": " << run.stats.init_message);
  REQUIRE(run.estimate.size() > 24);
  const double after = nsToSeconds(run.estimate.front().t) - start;
  const double percent = eval::evaluate(run.ground_truth, run.estimate).mean_position_error_percent;
  INFO("first pose after " << after << " s of data; mean error " << percent << " %");
  CHECK(after <= 1.0);
  CHECK(percent < max_percent);
  CHECK(run.stats.reinitializations == 0);
  CHECK_THAT(run.stats.init_message, Catch::Contains("initialised in motion"));
}

}  // namespace

TEST_CASE("a start in motion initialises within a second and tracks", "[e2e][init]") {
  SECTION("poster: events, frames and IMU; events and IMU") {
    const auto c = sim::suiteCase("moving-start-poster", 12.0);
    const Recorded r = simulate(c.params);
    initialisesAndTracks<estimator::EventsFramesImu>(r, c.start, 0.5);
    initialisesAndTracks<estimator::EventsImu>(r, c.start, 1.0);
  }
  SECTION("boxes: frames and IMU") {
    const auto c = sim::suiteCase("moving-start-boxes", 9.0);
    initialisesAndTracks<estimator::FramesImu>(simulate(c.params), c.start, 0.5);
  }
  SECTION("boxes with twice the usual gyro bias: the window learns it (its prior is loose after a start in motion)") {
    auto c = sim::suiteCase("moving-start-boxes", 9.0);
    c.params.imu.initial_gyro_bias_sigma = 0.01;  // rad/s per axis, not measured: the start is in motion
    initialisesAndTracks<estimator::EventsFramesImu>(simulate(c.params), c.start, 0.5);
  }
}

TEST_CASE("a start in motion in a sparse scene: few events, and few corners for the frames", "[e2e][init]") {
  auto c = sim::suiteCase("moving-start-shapes", 12.0);
  c.params.seed += 1000;  // efio_suite --seeds 3's second
  const Recorded r = simulate(c.params);
  // 15 000-event windows of 25-50 ms. Rendered from the whole window before the first
  // state, the unknown translation smeared the corners, and events + IMU waited 1.39 s for
  // a solution that explained the tracks (1.08 % then); from the last init.event_span it
  // starts after 0.51 s.
  initialisesAndTracks<estimator::EventsImu>(r, c.start, 1.0);
  // The frames track 3-11 corners at a time: waiting for 20 points with parallax, as the
  // events do, frames + IMU first posed after 3.10 s; 8 frame points suffice (0.93 s).
  initialisesAndTracks<estimator::FramesImu>(r, c.start, 1.0);
}

TEST_CASE("a hover entered mid-flight waits for parallax instead of initialising", "[e2e][init]") {
  sim::SimParams p;
  p.trajectory.kind = sim::MotionKind::Hover;
  p.trajectory.duration = 8.0;
  const Recorded r = simulate(p);
  const auto run = runFrom<estimator::EventsFramesImu>(r, 4.0);  // vibrating: not still either
  CHECK(run.estimate.empty());
  CHECK_THAT(run.stats.init_message, Catch::Contains("waiting for parallax"));
  CHECK_THAT(run.stats.init_message, Catch::Contains("sensor is moving"));
}
