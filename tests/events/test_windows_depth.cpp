#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "efio/camera/camera.hpp"
#include "efio/events/depth.hpp"
#include "efio/events/motion.hpp"
#include "efio/events/window.hpp"

using efio::Event;
using efio::EventBuffer;

namespace {
EventBuffer bufferWithRate(double rate_hz, double seconds) {
  EventBuffer b(1'000'000);
  const auto period = static_cast<efio::Duration>(1e9 / rate_hz);
  for (efio::Timestamp t = 0; t < efio::secondsToNs(seconds); t += period) b.push(Event{t, 1, 2, true});
  return b;
}
}  // namespace

TEST_CASE("fixed-count window: the N events before t_k, or all when fewer", "[events]") {
  const EventBuffer b = bufferWithRate(100'000, 1.0);  // one event every 10 µs
  const efio::events::FixedCountWindow w({15000});
  const auto s = w.select(b, efio::milliseconds(500));
  REQUIRE(s.size() == 15000);
  CHECK(s.back().t == efio::milliseconds(500));
  CHECK(s.front().t == efio::milliseconds(500) - 14999 * 10'000);
  CHECK(efio::events::FixedCountWindow({1'000'000}).select(b, efio::milliseconds(100)).size() == 10001);  // N > buffer
  CHECK(w.select(EventBuffer(10), 0).empty());
}

TEST_CASE("fixed-duration window: the events of the span up to and including t_k", "[events]") {
  const EventBuffer b = bufferWithRate(100'000, 1.0);
  const efio::events::FixedDurationWindow w({efio::milliseconds(30)});
  const auto s = w.select(b, efio::milliseconds(500));
  REQUIRE(s.size() == 3000);
  CHECK(s.front().t > efio::milliseconds(470));
  CHECK(s.back().t == efio::milliseconds(500));
}

TEST_CASE("event-rate gate flags no motion below 1e3 events/s over 20 ms", "[events]") {
  const efio::events::EventRateGate gate;
  const EventBuffer slow = bufferWithRate(500, 1.0), fast = bufferWithRate(5000, 1.0);
  CHECK(gate.rate(slow, efio::milliseconds(500)) == Approx(500).epsilon(0.1));
  CHECK(gate.isStill(slow, efio::milliseconds(500)));
  CHECK_FALSE(gate.isStill(fast, efio::milliseconds(500)));
  CHECK(gate.isStill(fast, efio::milliseconds(1100)));  // 100 ms after the last event
}

namespace {
// `n` events from t0 at `rate` (events/s), every `on_every`-th one ON (1: all ON, 0: none).
std::vector<Event> burst(efio::Timestamp t0, double rate, std::size_t n, std::size_t on_every) {
  std::vector<Event> v;
  for (std::size_t i = 0; i < n; ++i)
    v.push_back(Event{t0 + static_cast<efio::Timestamp>(1e9 * static_cast<double>(i) / rate), 1, 2, on_every > 0 && i % on_every == 0});
  return v;
}
}  // namespace

TEST_CASE("brightness steps: one polarity at three times the rate", "[events]") {
  efio::events::BrightnessStepDetector d;
  CHECK_FALSE(d.isStep(burst(0, 1e5, 1000, 2)));                 // the first window: the reference
  CHECK(d.isStep(burst(efio::milliseconds(50), 2e6, 1000, 0)));  // all OFF at 20x: the lights go out
  CHECK(d.isStep(burst(efio::milliseconds(60), 3e6, 1000, 1)));  // all ON: they come on (the reference stays 1e5)
  CHECK_FALSE(d.isStep(burst(efio::milliseconds(70), 2.5e5, 1000, 0)));  // one polarity at 2.5x: not yet
  // Each window that is not a step becomes the reference: 2.5e5, then 5e5.
  CHECK_FALSE(d.isStep(burst(efio::milliseconds(80), 5e5, 1000, 0)));
  CHECK(d.isStep(burst(efio::milliseconds(90), 2e6, 1000, 0)));  // 4x 5e5
}

TEST_CASE("brightness steps: after a step down the scene is darker until a step up", "[events]") {
  efio::events::BrightnessStepDetector d;
  CHECK_FALSE(d.isStep(burst(0, 1e5, 1000, 2)));
  CHECK_FALSE(d.darker());
  CHECK(d.isStep(burst(efio::milliseconds(50), 2e6, 1000, 0)));  // all OFF: the lights go out
  CHECK(d.darker());
  CHECK_FALSE(d.isStep(burst(efio::milliseconds(60), 1e5, 1000, 2)));  // the dark scene, moving
  CHECK(d.darker());
  CHECK(d.isStep(burst(efio::milliseconds(70), 3e6, 1000, 1)));  // all ON: they come on
  CHECK_FALSE(d.darker());
  CHECK(d.isStep(burst(efio::milliseconds(80), 3e6, 1000, 11)));  // 10 OFF in 11
  CHECK(d.darker());
  d.reset();
  CHECK_FALSE(d.darker());
}

TEST_CASE("brightness steps: a motion that starts suddenly is not one", "[events]") {
  efio::events::BrightnessStepDetector d;
  CHECK_FALSE(d.isStep(burst(0, 1e3, 100, 2)));                         // a hover
  CHECK_FALSE(d.isStep(burst(efio::milliseconds(200), 1e6, 1000, 2)));  // 1000x the rate, both polarities
  CHECK_FALSE(d.isStep(burst(efio::milliseconds(300), 1e7, 1000, 8)));  // 7 OFF in 8 (87.5 %): below 90 %
  CHECK(d.isStep(burst(efio::milliseconds(400), 4e7, 1000, 11)));       // 10 OFF in 11 (90.9 %), 4x that one
  d.reset();
  CHECK_FALSE(d.isStep(burst(efio::milliseconds(500), 1e7, 1000, 0)));  // no reference after a reset
  CHECK_FALSE(d.isStep(burst(0, 1e7, 1, 0)));                          // a single event tells nothing
}

TEST_CASE("depth sources: constant, median of landmarks, interpolated", "[events]") {
  using efio::events::LandmarkInView;
  CHECK_THROWS_WITH(efio::events::ConstantDepth({0.0}), "ConstantDepth: the depth must be positive and finite");
  CHECK_THROWS_AS(efio::events::ConstantDepth({NAN}), efio::ConfigError);
  CHECK(efio::events::ConstantDepth({4.0}).inverseDepth().constant == 0.25f);

  efio::events::MedianLandmarkDepth median;
  CHECK(median.inverseDepth().constant == 0.5f);  // the fallback before any landmark
  const std::vector<LandmarkInView> few = {{{10, 10}, 1.0f}, {{20, 20}, NAN}};
  median.update(few, 240, 180);
  CHECK(median.depth() == 2.0f);  // too few valid landmarks: unchanged
  const std::vector<LandmarkInView> lms = {{{10, 10}, 1.0f}, {{20, 20}, 3.0f}, {{30, 30}, -1.0f}, {{40, 40}, 2.0f},
                                           {{50, 50}, NAN}, {{60, 60}, 5.0f}, {{70, 70}, 4.0f}};
  median.update(lms, 240, 180);
  CHECK(median.depth() == 3.0f);  // median of 1 2 3 4 5, invalid ones skipped

  // A plane whose depth is linear in the pixel: interpolation inside the hull is exact.
  efio::events::InterpolatedDepth interp({2.0, 1});
  std::vector<LandmarkInView> plane;
  for (float u : {20.0f, 120.0f, 220.0f})
    for (float v : {20.0f, 90.0f, 160.0f}) plane.push_back({{u, v}, 1.0f + 0.01f * u + 0.005f * v});
  interp.update(plane, 240, 180);
  const auto map = interp.inverseDepth();
  REQUIRE(map.per_pixel);
  for (int v : {30, 75, 140})
    for (int u : {40, 100, 200}) {
      const float z = 1.0f + 0.01f * (u + 0.5f) + 0.005f * (v + 0.5f);
      INFO("pixel " << u << "," << v);
      CHECK(1.0f / map.per_pixel[v * 240 + u] == Approx(z).epsilon(1e-4));
    }
  // Outside the hull: the median of the landmarks (u = 120, v = 90: 1 + 1.2 + 0.45).
  CHECK(1.0f / map.per_pixel[5 * 240 + 5] == Approx(2.65f));
}

TEST_CASE("the image motion over a window, and its last events within a number of pixels", "[events]") {
  const efio::camera::Camera cam(240, 180, 200, 200, 119.5, 89.5);
  std::vector<Event> events;  // one every ms over the 200 ms before t_ref = 0.2 s
  for (int i = 0; i <= 200; ++i) events.push_back(Event{efio::milliseconds(i), 1, 2, true});
  const efio::Timestamp t_ref = events.back().t;
  // Panning about the camera's y axis at 1 rad/s: to first order a pixel at normalised
  // (x, y) moves by f θ (1 + x², x y); the 3x3 grid's mean, at 30 ms (θ = 0.03).
  const efio::events::ConstantVelocityMotion pan(t_ref, Eigen::Vector3d(0, 1, 0));
  double expected = 0;
  for (int i = 1; i <= 3; ++i)
    for (int j = 1; j <= 3; ++j) {
      const double x = (0.25 * i * 239 - 119.5) / 200, y = (0.25 * j * 179 - 89.5) / 200;
      expected += 200 * 0.03 * std::hypot(1 + x * x, x * y) / 9;
    }
  CHECK(efio::events::imageMotion(pan, cam, 2.0, t_ref - efio::milliseconds(30)) == Approx(expected).epsilon(0.02));
  CHECK(efio::events::imageMotion(pan, cam, 2.0, t_ref) == Approx(0).margin(1e-9));
  // 6 px of it: the last 6 / (200 · 1.06) s = 28 ms of events, whatever the depth.
  const auto within = efio::events::withinImageMotion(std::span<const Event>(events), pan, cam, 2.0, 6.0);
  REQUIRE(within.size() < events.size());
  CHECK(efio::events::imageMotion(pan, cam, 2.0, within.front().t) <= 6.0);
  CHECK(efio::events::imageMotion(pan, cam, 2.0, (&within.front() - 1)->t) > 6.0);
  const double grid_factor = expected / (200 * 0.03);  // the grid's mean |(1 + x², x y)|
  CHECK(efio::nsToSeconds(t_ref - within.front().t) == Approx(6.0 / (200 * grid_factor)).epsilon(0.05));
  CHECK(efio::events::withinImageMotion(std::span<const Event>(events), pan, cam, 8.0, 6.0).size() == within.size());
  // Sideways at 0.5 m/s: f v / d = 50 px/s at 2 m, 25 at 4 m (6 px: 120 and 240 ms, i.e.
  // the whole 200 ms).
  const efio::events::ConstantVelocityMotion side(t_ref, Eigen::Vector3d::Zero(), Eigen::Vector3d(0.5, 0, 0));
  const auto near = efio::events::withinImageMotion(std::span<const Event>(events), side, cam, 2.0, 6.0);
  CHECK(efio::nsToSeconds(t_ref - near.front().t) == Approx(0.12).epsilon(0.05));
  CHECK(efio::events::withinImageMotion(std::span<const Event>(events), side, cam, 4.0, 6.0).size() == events.size());
  // Still: every event.
  const efio::events::ConstantVelocityMotion still(t_ref, Eigen::Vector3d::Zero());
  CHECK(efio::events::withinImageMotion(std::span<const Event>(events), still, cam, 2.0, 6.0).size() == events.size());
}
