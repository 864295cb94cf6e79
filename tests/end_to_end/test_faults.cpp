// Faults the estimator must survive, each applied to the same simulated sequence (8 s of the
// poster, hand-held 6-DoF motion after 1.5 s still): gaps in every stream, an IMU dropout,
// black frames, a burst of events, a kidnap, an offset accelerometer, corrupt IMU samples.
// In each case: no crash, no non-finite pose, and estimates go on to the end
// (re-initialising when it must, and counting it); where the estimator can ride the fault
// out, accuracy is checked too.
#include "efio/estimator/run.hpp"
#undef CHECK  // glog's CHECK, from Ceres

#include <catch2/catch.hpp>

#include <algorithm>
#include <iterator>
#include <random>

#include "efio/core/memory_source.hpp"
#include "efio/eval/metrics.hpp"
#include "efio/plugins/sim/simulator.hpp"
#include "recorded.hpp"

using namespace efio;
using test::Recorded;
using test::runOn;

namespace {

constexpr Timestamp kSecond = 1'000'000'000;

const Recorded& clean() {
  static const Recorded r = [] {
    sim::SimParams p;
    p.trajectory.kind = sim::MotionKind::SixDof;
    p.trajectory.duration = 8.0;
    return test::simulate(p);
  }();
  return r;
}

bool inside(Timestamp t, double from, double to) { return t >= Timestamp(from * kSecond) && t < Timestamp(to * kSecond); }


// The properties every fault must keep.
void survives(const estimator::RunResult& r, double last_gt_s) {
  REQUIRE(!r.outputs.empty());
  std::size_t bad = 0;
  for (const auto& o : r.outputs)
    bad += !(o.T_W_C.translation().allFinite() && o.T_W_C.quaternion().coeffs().allFinite() && o.v_W.allFinite());
  CHECK(bad == 0);
  CHECK(nsToSeconds(r.outputs.back().t) > last_gt_s - 0.2);  // estimates to the end
}

// An IMU gap ends the estimate; when the IMU is back, the Initializer starts a new gauge
// in motion: once, saying so, within 1 s of data after the gap, and as accurate as the rest
// of the run (each gauge aligned on its own: nothing links it to the one before).
void restartedOnce(const estimator::RunResult& r, double gap_end_s) {
  CHECK(r.stats.reinitializations == 1);
  std::size_t during = 0, flagged = 0;
  for (const auto& o : r.outputs) {
    during += nsToSeconds(o.t) > 4.05 && nsToSeconds(o.t) < gap_end_s;
    flagged += o.status == estimator::TrackingStatus::Reinitialized;
  }
  CHECK(during == 0);  // no made-up estimates inside the gap
  CHECK(flagged == 1);
  REQUIRE(r.new_gauges.size() == 1);
  CHECK(r.outputs.back().gauge == 1);
  const double restart_after = nsToSeconds(r.new_gauges.front()) - gap_end_s;
  const auto m = eval::evaluate(r.ground_truth, r.estimate, {.new_gauges = r.new_gauges});
  INFO("new gauge after " << restart_after << " s of data; mean position error " << m.mean_position_error_percent << " % of "
                          << m.distance << " m");
  CHECK(restart_after < 1.0);
  CHECK(m.mean_position_error_percent <= 0.5);
}

double meanErrorPercent(const estimator::RunResult& r) {
  const auto m = eval::evaluate(r.ground_truth, r.estimate);
  return m.mean_position_error_percent;
}

}  // namespace

TEST_CASE("the estimator survives faults in its input", "[e2e][faults]") {
  const Recorded& base = clean();
  const double end = nsToSeconds(base.all.ground_truth.back().t);

  SECTION("a 0.5 s gap in every stream") {
    Recorded r = base;
    std::erase_if(r.all.events, [](const Event& e) { return inside(e.t, 4.0, 4.5); });
    std::erase_if(r.all.imu, [](const ImuSample& s) { return inside(s.t, 4.0, 4.5); });
    std::erase_if(r.all.frames, [](const Frame& f) { return inside(f.t, 4.0, 4.5); });
    const auto result = runOn<estimator::EventsFramesImu>(r);
    survives(result, end);
    restartedOnce(result, 4.5);
  }

  SECTION("a 0.5 s IMU dropout while events and frames go on") {
    Recorded r = base;
    std::erase_if(r.all.imu, [](const ImuSample& s) { return inside(s.t, 4.0, 4.5); });
    const auto result = runOn<estimator::EventsFramesImu>(r);
    survives(result, end);
    restartedOnce(result, 4.5);
  }

  SECTION("frames all black for 3 s: the events carry the estimate") {
    // New images: a copy of a cv::Mat shares its pixels with base, and writing into them
    // (setTo, or assigning a MatExpr such as Mat::zeros) would blacken every later section.
    Recorded r = base;
    for (auto& f : r.all.frames)
      if (inside(f.t, 3.0, 6.0)) f.image = cv::Mat(f.image.size(), f.image.type(), cv::Scalar(0));
    const auto result = runOn<estimator::EventsFramesImu>(r);
    survives(result, end);
    const double e = meanErrorPercent(result);
    INFO("mean position error " << e << " %, " << result.stats.reinitializations << " re-initialisations");
    CHECK(result.stats.reinitializations == 0);
    CHECK(e < 1.0);
  }

  SECTION("a burst of events at 10x the normal rate, over the whole sensor, for 0.3 s") {
    Recorded r = base;
    const double normal = r.all.events.size() / nsToSeconds(r.all.events.back().t - r.all.events.front().t);
    const std::size_t extra = static_cast<std::size_t>(9 * normal * 0.3);
    std::mt19937 rng(3);
    EventArray burst(extra);
    for (auto& e : burst)
      e = {Timestamp(4.0 * kSecond) + Timestamp(rng() % 300'000'000), static_cast<std::uint16_t>(rng() % 240),
           static_cast<std::uint16_t>(rng() % 180), (rng() & 1) != 0};
    r.all.events.insert(r.all.events.end(), burst.begin(), burst.end());
    std::stable_sort(r.all.events.begin(), r.all.events.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
    const auto result = runOn<estimator::EventsFramesImu>(r);
    survives(result, end);
    const double e = meanErrorPercent(result);
    INFO(extra << " burst events; mean position error " << e << " %, " << result.stats.reinitializations << " re-initialisations");
    CHECK(e < 1.0);
    const auto ei = runOn<estimator::EventsImu>(r);  // and without frames to fall back on
    survives(ei, end);
  }

  SECTION("a kidnap: the sequence again from its start, without a break in the IMU") {
    // At the seam the camera is back where it began, still, metres and tens of degrees
    // away; the IMU has no gap. It must start a new gauge within 1 s and never report
    // tracking in the old one after the seam.
    Recorded r = base;
    const Timestamp first = base.all.imu.front().t, seam = base.all.imu.back().t + milliseconds(1);
    const auto again = [&](auto& out, const auto& in) {
      for (auto x : in)
        if (x.t >= first) {
          x.t += seam - first;
          out.push_back(x);
        }
    };
    again(r.all.events, base.all.events);
    again(r.all.imu, base.all.imu);
    again(r.all.frames, base.all.frames);
    again(r.all.ground_truth, base.all.ground_truth);
    const auto result = runOn<estimator::EventsFramesImu>(r);
    survives(result, nsToSeconds(r.all.ground_truth.back().t));
    REQUIRE(result.new_gauges.size() == 1);
    const double after = nsToSeconds(result.new_gauges.front() - seam);
    std::size_t old_gauge_after_seam = 0;
    for (const auto& o : result.outputs) old_gauge_after_seam += o.gauge == 0 && o.t > seam;
    const auto m = eval::evaluate(result.ground_truth, result.estimate, {.new_gauges = result.new_gauges});
    INFO("new gauge " << after << " s after the seam; mean position error " << m.mean_position_error_percent << " % of "
                      << m.distance << " m");
    CHECK(after > 0);
    CHECK(after < 1.0);
    CHECK(old_gauge_after_seam == 0);
    CHECK(m.mean_position_error_percent < 0.5);
  }

  SECTION("an accelerometer off by 3 m/s^2 for 1.5 s: lost, lost again, then a new gauge") {
    // No gap and nothing non-finite: the IMU just stops agreeing with the tracks, and the
    // window follows it (no IMU residual shows it) while the frontends drop every landmark
    // that no longer reprojects. The estimate disowns its landmarks: lost. The restart from
    // the last healthy estimate carries the same wrong IMU and is lost again within
    // relost_window, so the Initializer starts a new gauge, once the IMU agrees again.
    Recorded r = base;
    for (auto& s : r.all.imu)
      if (inside(s.t, 4.0, 5.5)) s.acc.x() += 3.0;
    const auto result = runOn<estimator::EventsFramesImu>(r);
    survives(result, end);
    std::size_t lost = 0;
    double first_lost = 0;
    for (const auto& o : result.outputs)
      if (o.status == estimator::TrackingStatus::Lost && !lost++) first_lost = nsToSeconds(o.t) - 4.0;
    INFO(lost << " lost, the first " << first_lost << " s into the fault; " << result.new_gauges.size() << " new gauges");
    REQUIRE(result.new_gauges.size() == 1);
    const Timestamp gauge = result.new_gauges.front();
    const double restart = nsToSeconds(gauge) - 5.5;
    // The new gauge, on its own: as accurate as a run that began there.
    Trajectory after;
    std::copy_if(result.estimate.begin(), result.estimate.end(), std::back_inserter(after), [&](const auto& e) { return e.t >= gauge; });
    const auto m = eval::evaluate(result.ground_truth, after);
    INFO(lost << " lost, the first " << first_lost << " s into the fault; a new gauge " << restart
              << " s after it, then a mean position error of " << m.mean_position_error_percent << " % of " << m.distance << " m");
    CHECK(lost >= 2);
    CHECK(result.stats.lost == lost);
    CHECK(first_lost < 0.6);
    CHECK(restart < 1.0);
    CHECK(result.outputs.back().gauge == 1);
    // Over the 1.6 s left. The lost-again restart came at 5.15 s, inside the fault, and the
    // new gauge is initialised in motion from 1.1-1.25 s of tracks that begin there: with
    // 0.35 s of the faulty accelerometer in them it still explains the tracks (RMS 1.46-1.48
    // sigma of the 1.5 allowed). Measured 1.82 % with the 8 ms event frames before the first
    // state (1.5-2.2 % with 4-16 ms; 0.52 % with the whole window, whose solution came 0.13 s
    // later): docs/initialisation.md.
    CHECK(m.mean_position_error_percent < 2.5);
  }

  SECTION("NaN and absurd IMU samples are rejected and counted, not integrated") {
    Recorded r = base;
    std::size_t k = 0;
    for (auto& s : r.all.imu) {
      if (!inside(s.t, 3.0, 7.0) || ++k % 500 != 0) continue;
      if ((k / 500) % 2) s.gyro.x() = std::numeric_limits<double>::quiet_NaN();
      else s.acc.z() = 5e4;  // m/s²
    }
    const auto result = runOn<estimator::EventsFramesImu>(r);
    survives(result, end);
    CHECK(result.dropped.invalid_imu == k / 500);
    CHECK(result.dropped.invalid_imu >= 7);
    CHECK(result.stats.reinitializations == 0);
    CHECK(meanErrorPercent(result) < 1.0);
  }
}
