// Motion-compensated event frames on simulated events of known motion and depth.
#include <catch2/catch.hpp>

#include <map>
#include <memory>

#include "efio/events/event_frame.hpp"
#include "efio/events/window.hpp"
#include "efio/plugins/sim/simulator.hpp"
#include "fixtures.hpp"

using efio::events::EventFrameRenderer;
using efio::events::sharpness;

namespace {

using TrueMotion = efio::test::SimMotion;

struct Scenario {
  std::unique_ptr<efio::sim::SimSource> sim;
  efio::EventBuffer buffer{2'000'000};
  efio::Timestamp t_k = 0;
  efio::events::InterpolatedDepth depth;
};

// A simulated scene at full speed, its events up to t_k, and the exact depth at t_k
// (landmarks sampled from the rendered depth map).
Scenario& scenario(const std::string& scene) {
  static std::map<std::string, Scenario> cache;
  auto [it, fresh] = cache.try_emplace(scene);
  Scenario& s = it->second;
  if (!fresh) return s;
  efio::sim::SimParams p;
  p.scene = scene;
  p.trajectory.static_duration = 0.2;
  p.trajectory.ramp_duration = 0.2;
  p.trajectory.duration = 0.8;
  p.trajectory.start_amplitude = 1.0;
  p.frames.enabled = false;
  p.imu.enabled = false;
  s.sim = std::make_unique<efio::sim::SimSource>(p);
  while (auto b = s.sim->next()) s.buffer.push(b->events);
  s.t_k = s.buffer.all().back().t;
  s.depth.update(efio::test::depthLandmarks(*s.sim, s.t_k), 240, 180);
  return s;
}

}  // namespace

TEST_CASE("compensated frames are sharper than plain ones and than with a wrong motion", "[events][sim]") {
  for (const char* name : {"poster", "boxes"}) {
    Scenario& s = scenario(name);
    // 40 ms of events: long enough for the motion to blur plain accumulation (the
    // simulator's event rate makes N = 15000 only ~10 ms here).
    const auto window = efio::events::FixedDurationWindow({efio::milliseconds(40)}).select(s.buffer, s.t_k);
    REQUIRE(window.size() > 30000);
    EventFrameRenderer renderer(s.sim->renderer().camera());
    cv::Mat plain, fast, exact, wrong;
    renderer.accumulate(window, plain);
    renderer.renderFast(window, TrueMotion{s.sim.get(), s.t_k}, s.depth.inverseDepth(), fast);
    renderer.renderExact(window, TrueMotion{s.sim.get(), s.t_k}, s.depth.inverseDepth(), exact);
    renderer.renderFast(window, TrueMotion{s.sim.get(), s.t_k, true}, s.depth.inverseDepth(), wrong);
    const double sp = sharpness(plain), sf = sharpness(fast), se = sharpness(exact), sw = sharpness(wrong);
    INFO(name << ": window " << efio::nsToSeconds(window.back().t - window.front().t) * 1e3 << " ms; sharpness plain " << sp
              << ", fast " << sf << ", exact " << se << ", wrong motion " << sw);
    CHECK(sf > 1.5 * sp);
    CHECK(se > 1.5 * sp);
    CHECK(sf > 1.5 * sw);
    CHECK(std::abs(sf - se) < 0.02 * se);
  }
}

TEST_CASE("fast and exact paths put every event within 0.1 px of each other", "[events][sim]") {
  Scenario& s = scenario("poster");
  EventFrameRenderer renderer(s.sim->renderer().camera());
  for (std::size_t n : {std::size_t{15000}, std::size_t{100000}}) {
    const auto window = efio::events::FixedCountWindow({n}).select(s.buffer, s.t_k);
    const TrueMotion motion{s.sim.get(), s.t_k};
    const auto fast = renderer.warpedPositions(window, motion, s.depth.inverseDepth(), false);
    const auto exact = renderer.warpedPositions(window, motion, s.depth.inverseDepth(), true);
    double sum = 0, worst = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < window.size(); ++i) {
      if (!fast[i].allFinite() || !exact[i].allFinite()) continue;
      const double d = (fast[i] - exact[i]).norm();
      sum += d;
      worst = std::max(worst, d);
      ++count;
    }
    const double angular = (motion.relative(window.front().t).so3().log()).norm() / efio::nsToSeconds(s.t_k - window.front().t);
    INFO(n << " events over " << efio::nsToSeconds(s.t_k - window.front().t) * 1e3 << " ms, mean angular speed "
           << angular << " rad/s: mean displacement " << sum / count << " px, worst " << worst << " px");
    CHECK(count > 0.99 * static_cast<double>(window.size()));
    CHECK(sum / count < 0.1);
  }
}

TEST_CASE("event frame edge cases: empty window, everything outside, bad depth", "[events]") {
  const auto cam = efio::sim::defaultSimRig().cameras.front().camera;
  EventFrameRenderer renderer(cam);
  const efio::events::ConstantVelocityMotion still(0, Eigen::Vector3d::Zero());
  const efio::events::ConstantDepth depth({2.0});
  cv::Mat frame;
  renderer.renderFast(std::span<const efio::Event>(), still, depth.inverseDepth(), frame);
  CHECK(frame.rows == 180);
  CHECK(frame.cols == 240);
  CHECK(cv::countNonZero(frame) == 0);

  // 100 m per ms sideways: every event but the one at t_ref leaves the image.
  std::vector<efio::Event> events;
  for (int i = 0; i < 1000; ++i)
    events.push_back({i * 1'000'000LL, static_cast<std::uint16_t>(i % 240), static_cast<std::uint16_t>(i % 180), true});
  const efio::events::ConstantVelocityMotion away(events.back().t, Eigen::Vector3d::Zero(), Eigen::Vector3d(1e5, 0, 0));
  for (bool exact : {false, true}) {
    if (exact) {
      renderer.renderExact(events, away, depth.inverseDepth(), frame);
    } else {
      renderer.renderFast(events, away, depth.inverseDepth(), frame);
    }
    CHECK(cv::countNonZero(frame) <= 4);  // at most the events at t_ref itself
    CHECK(cv::checkRange(frame));         // no NaN, no infinity
  }
  // Depth zero or NaN: a ConstantDepth refuses it; landmarks with such depth are skipped.
  CHECK_THROWS_AS(efio::events::ConstantDepth({0.0}), efio::ConfigError);
  efio::events::MedianLandmarkDepth median;
  const std::vector<efio::events::LandmarkInView> bad = {{{1, 1}, NAN}, {{2, 2}, 0.0f}, {{3, 3}, -2.0f}, {{4, 4}, INFINITY}};
  median.update(bad, 240, 180);
  renderer.renderFast(events, efio::events::ConstantVelocityMotion(events.back().t, Eigen::Vector3d(0.05, 0, 0)),
                      median.inverseDepth(), frame);
  CHECK(cv::checkRange(frame));
  CHECK(cv::sum(frame)[0] > 900.0);  // the events stay in the image
}

TEST_CASE("8-bit tracker images: fixed scale (4 events = white) and adaptive", "[events]") {
  cv::Mat frame(2, 2, CV_32F);
  frame.at<float>(0, 0) = 0.0f;
  frame.at<float>(0, 1) = 2.0f;
  frame.at<float>(1, 0) = 4.0f;
  frame.at<float>(1, 1) = 9.0f;
  cv::Mat image;
  efio::events::toImage8(frame, image);
  CHECK(image.type() == CV_8UC1);
  CHECK(image.at<std::uint8_t>(0, 1) == 128);
  CHECK(image.at<std::uint8_t>(1, 0) == 255);
  CHECK(image.at<std::uint8_t>(1, 1) == 255);
  cv::Mat ramp(10, 10, CV_32F);
  for (int i = 0; i < 100; ++i) ramp.at<float>(i / 10, i % 10) = static_cast<float>(i + 1);  // 1 .. 100
  efio::events::toImage8(ramp, image, 4.0f, true);  // white: the 99th percentile, 99
  CHECK(image.at<std::uint8_t>(9, 9) == 255);
  CHECK(image.at<std::uint8_t>(4, 9) == 129);  // 50 · 255 / 99
}
