// A slice of the hard-conditions suite (plugins/sim suite.hpp; `efio_suite` runs it all):
// HDR as a saturated third of every frame, a hover that ends in slow motion, a hover seen
// by frames with few corners, the lights going out and on, and frames that go wrong
// (over-exposed, then from another scene). The frames must not make the
// fusion worse than the events alone, the hold must let go, and a bad estimate must be
// flagged, never reported as tracking while it drifts off.
#include "efio/estimator/run.hpp"
#undef CHECK  // glog's CHECK, from Ceres

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "efio/core/memory_source.hpp"
#include "efio/eval/metrics.hpp"
#include "efio/plugins/sim/suite.hpp"
#include "recorded.hpp"

using namespace efio;
using test::Recorded;
using test::runOn;
using test::simulate;

namespace {


double percent(const estimator::RunResult& r) { return eval::evaluate(r.ground_truth, r.estimate).mean_position_error_percent; }

// Position error of each output against the truth, both relative to their first poses
// with the first orientations aligned.
std::vector<double> errorsFromStart(const estimator::RunResult& r) {
  const StampedPose& first = r.estimate.front();
  const auto gt0 = eval::interpolateAt(r.ground_truth, first.t);
  REQUIRE(gt0);
  const SO3 R_est_gt = first.pose.so3() * gt0->so3().inverse();
  std::vector<double> out;
  for (const auto& e : r.estimate) {
    const auto gt = eval::interpolateAt(r.ground_truth, e.t);
    out.push_back(gt ? ((e.pose.translation() - first.pose.translation()) - R_est_gt * (gt->translation() - gt0->translation())).norm() : 0.0);
  }
  return out;
}

}  // namespace

TEST_CASE("a saturated third of every frame does not pull events, frames and IMU off", "[e2e][hard]") {
  const Recorded r = simulate(sim::suiteCase("hdr-image-poster-g0.15", 8.0).params);
  const auto efi = runOn<estimator::EventsFramesImu>(r);
  const auto ei = runOn<estimator::EventsImu>(r);
  const double e_efi = percent(efi), e_ei = percent(ei);
  INFO("E+F+I " << e_efi << " %, E+I " << e_ei << " %");
  CHECK(e_efi < 0.5);
  CHECK(e_efi < 1.2 * e_ei + 0.05);
  // No frame feature sits in the clipped third or on its border.
  std::size_t frame_tracks = 0;
  for (const auto& o : efi.outputs) frame_tracks += o.sensors[1].tracks;
  CHECK(frame_tracks > 0);
  for (const auto& o : efi.outputs) CHECK(o.sensors[1].usable < 0.68);
}

TEST_CASE("the hold lets go when a hover ends in slow motion", "[e2e][hard]") {
  // Three of the suite's runs (efio_suite --seeds 3 --only hover-move). The target is 2 cm
  // after the move (with the hold at 2 px and no release: 14 cm on other data). Poster seed
  // 2041 reached 5.7 cm when the slow motion made no keyframe (at 15 px of parallax),
  // boxes seed 42 2.7 cm when holds began in the turnarounds of the motion.
  struct Case {
    const char* name;
    unsigned seed;
    double bound;  // m, the worst error after the move
  };
  for (const Case& k : {Case{"hover-move-poster", 41, 0.025}, Case{"hover-move-poster", 2041, 0.03}, Case{"hover-move-boxes", 42, 0.02}}) {
    auto c = sim::suiteCase(k.name, 12.0);
    c.params.seed = k.seed;
    const Recorded r = simulate(c.params);
    const auto efi = runOn<estimator::EventsFramesImu>(r);
    const auto errors = errorsFromStart(efi);
    double before = 0, after = 0;
    std::size_t held_before = 0;
    for (std::size_t i = 0; i < errors.size(); ++i) {
      const double t = nsToSeconds(efi.estimate[i].t);
      if (t < c.move_start) before = std::max(before, errors[i]), held_before += efi.outputs[i].hold;
      else after = std::max(after, errors[i]);
    }
    INFO(k.name << " seed " << k.seed << ": worst error before the move " << before << " m, after " << after << " m; held on "
                << held_before << " frames");
    CHECK(held_before > 50);  // the hover was held
    CHECK(before < 0.01);
    CHECK(after < k.bound);  // measured 1.9, 1.8 and 1.5 cm (docs/results.md)
  }
}

TEST_CASE("frames with few corners hold a hover with the IMU", "[e2e][hard]") {
  // The shapes give the frames 4-9 corners; with the hover test needing 10 tracks, F+I
  // never held there and drifted on the IMU alone (this seed: 71 cm after 7 s, 3 m after
  // 12 s). Measured with 5: held on 100 of 144 frames, worst 5.5 cm (E+F+I: 1.4 cm).
  sim::SimParams p;
  p.scene = "shapes";
  p.trajectory.kind = sim::MotionKind::Hover;
  p.trajectory.duration = 7.0;
  p.seed = 325;
  const Recorded r = simulate(p);
  const auto fi = runOn<estimator::FramesImu>(r);
  REQUIRE(fi.estimate.size() > 100);
  const auto errors = errorsFromStart(fi);
  const double worst = *std::max_element(errors.begin(), errors.end());
  const auto held = std::count_if(fi.outputs.begin(), fi.outputs.end(), [](const auto& o) { return o.hold; });
  INFO("worst error " << worst << " m, held on " << held << " of " << fi.outputs.size() << " frames");
  CHECK(held > static_cast<std::ptrdiff_t>(fi.outputs.size() / 2));
  CHECK(worst < 0.1);
}

TEST_CASE("the lights going out and on: the events carry on, no restart", "[e2e][hard]") {
  // Every pixel fires at once, all OFF (then all ON): windows of those events show noise,
  // and tracking on them ended every event track: E+I restarted at each (`efio_run
  // --sim-motion translation --sim-lights-off 5,3 --sim-seed 44`: 2 restarts, and E+F+I
  // 24 % behind E+I's segments). They are not tracked now; the tracks go on after them.
  sim::SuiteCase c = sim::suiteCase("lights-off-poster", 10.0);
  c.params.trajectory.kind = sim::MotionKind::TranslationOnly;
  c.params.seed = 44;
  const Recorded r = simulate(c.params);
  const auto ei = runOn<estimator::EventsImu>(r);
  const auto efi = runOn<estimator::EventsFramesImu>(r);
  const double e_ei = percent(ei), e_efi = percent(efi);
  INFO("E+I " << e_ei << " %, " << ei.stats.brightness_steps << " steps, " << ei.stats.reinitializations
              << " restarts; E+F+I " << e_efi << " %, " << efi.stats.brightness_steps << " steps");
  CHECK(ei.stats.reinitializations == 0);
  CHECK(ei.stats.brightness_steps >= 2);  // out and on
  CHECK(ei.stats.brightness_steps <= 4);
  CHECK(efi.stats.reinitializations == 0);
  CHECK(e_ei < 0.5);
  CHECK(e_efi < 0.5);
  CHECK(e_efi < 1.2 * e_ei);
}

TEST_CASE("in the dark, with pixels that slow down there, the event windows hold no stale events", "[e2e][hard]") {
  // lights-off-slow-shapes, 8 s: the light ÷50 from 3.6 to 6 s, the pixels' cut-off 300 Hz
  // at radiance 1 (60 ms at the dark shapes'). Without a bound the 15 000 events of a
  // window reach back 50-90 ms there (25-40 ms in the light).
  const auto c = sim::suiteCase("lights-off-slow-shapes", 8.0);
  const double off = c.params.illumination.lights_off_start, on = off + c.params.illumination.lights_off_duration;
  const Recorded r = simulate(c.params);
  estimator::Params<estimator::EventsImu> unbounded;
  unbounded.dark_max_flow = 0;
  const auto bounded = runOn<estimator::EventsImu>(r), open = runOn<estimator::EventsImu>(r, unbounded);
  // The windows of the frames after the light went down (and until it came up: `darker`).
  const auto windowsInTheDark = [&](const estimator::RunResult& run) {
    std::vector<double> spans;
    std::size_t darker_in_the_light = 0;
    for (const auto& o : run.outputs) {
      const double t = nsToSeconds(o.t);
      if (o.darker && !(t > off && t < on + 0.1)) ++darker_in_the_light;
      if (o.darker && std::isfinite(o.event_window)) spans.push_back(o.event_window);
    }
    CHECK(darker_in_the_light == 0);
    REQUIRE(spans.size() > 20);  // of about 58 frames in the dark (a restart there has no outputs)
    std::nth_element(spans.begin(), spans.begin() + spans.size() / 2, spans.end());
    return spans[spans.size() / 2];
  };
  const double median = windowsInTheDark(bounded), open_median = windowsInTheDark(open);
  INFO("median window in the dark: " << median << " s with the bound, " << open_median << " s without");
  CHECK(open_median > 0.05);
  CHECK(median < 0.7 * open_median);
  // Until the light went down, the same windows to the nanosecond.
  std::size_t before = 0;
  for (std::size_t i = 0; i < std::min(bounded.outputs.size(), open.outputs.size()) && nsToSeconds(bounded.outputs[i].t) < off; ++i) {
    REQUIRE(bounded.outputs[i].t == open.outputs[i].t);
    const double a = bounded.outputs[i].event_window, b = open.outputs[i].event_window;
    CHECK((a == b || (std::isnan(a) && std::isnan(b))));
    ++before;
  }
  CHECK(before > 50);
}

TEST_CASE("frames that go wrong are flagged or held, never a silent drift", "[e2e][hard]") {
  sim::SimParams p;
  p.trajectory.duration = 8.0;
  p.seed = 7;
  Recorded r = simulate(p);
  SECTION("white (a wrong exposure): frames and IMU alone are IMU-only, not tracking") {
    for (auto& f : r.all.frames)
      if (nsToSeconds(f.t) > 4.0 && nsToSeconds(f.t) < 7.0) f.image.setTo(255);
    const auto fi = runOn<estimator::FramesImu>(r);
    const auto errors = errorsFromStart(fi);
    std::size_t imu_only = 0;
    for (std::size_t i = 0; i < errors.size(); ++i) {
      const auto s = fi.outputs[i].status;
      imu_only += s == estimator::TrackingStatus::ImuOnly;
      if (s == estimator::TrackingStatus::Tracking) CHECK(errors[i] < 0.2);
    }
    CHECK(imu_only > 0);
    const auto efi = runOn<estimator::EventsFramesImu>(r);  // with the events: held
    INFO("E+F+I " << percent(efi) << " %");
    CHECK(percent(efi) < 0.5);
    for (const auto& o : efi.outputs) CHECK(o.status == estimator::TrackingStatus::Tracking);
  }
  SECTION("8x over-exposed, mostly saturated: held") {
    for (auto& f : r.all.frames)
      if (nsToSeconds(f.t) > 4.0 && nsToSeconds(f.t) < 7.0) f.image.convertTo(f.image, -1, 8.0, 0.0);
    for (const auto& run : {runOn<estimator::FramesImu>(r), runOn<estimator::EventsFramesImu>(r)}) {
      const auto errors = errorsFromStart(run);
      for (std::size_t i = 0; i < errors.size(); ++i)
        if (run.outputs[i].status == estimator::TrackingStatus::Tracking) CHECK(errors[i] < 0.2);
    }
  }
  SECTION("from another scene and motion: flagged, or the estimate holds") {
    sim::SimParams q = p;
    q.scene = "boxes";
    q.seed = 8;
    const Recorded other = simulate(q);
    for (std::size_t k = 0; k < r.all.frames.size() && k < other.all.frames.size(); ++k)
      if (nsToSeconds(r.all.frames[k].t) > 4.0) r.all.frames[k].image = other.all.frames[k].image;
    const auto fi = runOn<estimator::FramesImu>(r);
    const auto errors = errorsFromStart(fi);
    for (std::size_t i = 0; i < errors.size(); ++i)
      if (fi.outputs[i].status == estimator::TrackingStatus::Tracking) CHECK(errors[i] < 0.5);
    const auto efi = runOn<estimator::EventsFramesImu>(r);
    INFO("E+F+I " << percent(efi) << " %, " << efi.stats.lost << " lost");
    const auto e = errorsFromStart(efi);
    for (std::size_t i = 0; i < e.size(); ++i)
      if (efi.outputs[i].status == estimator::TrackingStatus::Tracking) CHECK(e[i] < 0.5);
  }
}
