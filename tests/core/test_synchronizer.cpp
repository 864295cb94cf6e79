#include <catch2/catch.hpp>

#include "efio/core/memory_source.hpp"
#include "efio/core/synchronizer.hpp"

using efio::Bundle;
using efio::Event;
using efio::ImuSample;
using efio::MemorySource;
using efio::Synchronizer;
using efio::SynchronizerParams;
using efio::Timestamp;

namespace {

// IMU readings linear in time, so interpolation at the boundaries is exact.
ImuSample linearImu(Timestamp t) {
  const double s = efio::nsToSeconds(t);
  return {t, Eigen::Vector3d(1.0 + 2.0 * s, -3.0 * s, 9.81), Eigen::Vector3d(0.5 * s, 0.1, -s)};
}

efio::Batch sequence(double seconds) {
  efio::Batch b;
  for (Timestamp t = 0; t <= efio::secondsToNs(seconds); t += 997'000) b.imu.push_back(linearImu(t));  // ~1 kHz, off-grid
  for (Timestamp t = 1000; t <= efio::secondsToNs(seconds); t += 3'331) {
    b.events.push_back({t, static_cast<std::uint16_t>(t % 240), static_cast<std::uint16_t>(t % 180), (t / 3331) % 2 == 0});
    if (t % 7 == 0) b.events.push_back(b.events.back());  // equal timestamps happen
  }
  for (Timestamp t = 20'000'000; t <= efio::secondsToNs(seconds); t += 41'666'667) {
    efio::Frame f;
    f.t = t;
    f.image = cv::Mat(180, 240, CV_8UC1, cv::Scalar(static_cast<int>(t / 41'666'667)));
    b.frames.push_back(f);
  }
  return b;
}

std::vector<Bundle> drain(Synchronizer& sync) {
  std::vector<Bundle> out;
  while (auto b = sync.next()) out.push_back(std::move(*b));
  return out;
}

void checkBoundaries(const std::vector<Bundle>& bundles, Timestamp offset = 0) {
  for (std::size_t k = 0; k < bundles.size(); ++k) {
    const auto& b = bundles[k];
    if (b.imu_gap) continue;
    REQUIRE(b.imu.size() >= 2);
    CHECK(b.imu.back().t == b.t);
    const ImuSample expected = linearImu(b.t + offset);  // the reading the IMU had at camera time t
    CHECK((b.imu.back().acc - expected.acc).norm() < 1e-12);
    CHECK((b.imu.back().gyro - expected.gyro).norm() < 1e-12);
    if (k > 0) {
      CHECK(b.imu.front().t == bundles[k - 1].t);
      CHECK(b.imu.front() == bundles[k - 1].imu.back());
    }
    for (std::size_t i = 1; i < b.imu.size(); ++i) CHECK(b.imu[i].t > b.imu[i - 1].t);
  }
}

}  // namespace

TEST_CASE("frame bundles cover every measurement exactly once, in order", "[synchronizer]") {
  const efio::Batch all = sequence(1.0);
  MemorySource source({"memory"}, all, efio::milliseconds(13));
  Synchronizer sync(source);
  const auto bundles = drain(sync);
  REQUIRE(bundles.size() == all.frames.size());

  std::vector<Event> events;
  std::vector<ImuSample> inner;  // every IMU sample except the interpolated boundaries
  for (std::size_t k = 0; k < bundles.size(); ++k) {
    const auto& b = bundles[k];
    CHECK(b.index == k);
    REQUIRE(b.frame);
    CHECK(b.frame->t == all.frames[k].t);
    CHECK(b.t == all.frames[k].t);
    for (const auto& e : b.events) {
      CHECK(e.t <= b.t);
      if (k > 0) CHECK(e.t > bundles[k - 1].t);
    }
    events.insert(events.end(), b.events.begin(), b.events.end());
    for (std::size_t i = k == 0 ? 0 : 1; i + 1 < b.imu.size(); ++i) inner.push_back(b.imu[i]);
  }
  std::vector<Event> expected_events;
  for (const auto& e : all.events)
    if (e.t <= all.frames.back().t) expected_events.push_back(e);
  CHECK(events == expected_events);
  std::vector<ImuSample> expected_imu;
  for (const auto& s : all.imu)
    if (s.t < all.frames.back().t) expected_imu.push_back(s);
  CHECK(inner == expected_imu);
  checkBoundaries(bundles);
}

TEST_CASE("the camera-IMU time offset moves IMU samples onto the camera clock", "[synchronizer]") {
  MemorySource source({"memory"}, sequence(0.5));
  SynchronizerParams p;
  p.time_offset_cam_imu = efio::microseconds(2400);  // the ECD DAVIS: IMU lags by 2.4 ms
  Synchronizer sync(source, p);
  const auto bundles = drain(sync);
  REQUIRE(bundles.size() > 5);
  checkBoundaries(bundles, p.time_offset_cam_imu);
}

TEST_CASE("fixed-rate and event-count clocks without frames", "[synchronizer]") {
  efio::Batch all = sequence(0.6);
  all.frames.clear();
  SECTION("fixed rate") {
    MemorySource source({"memory"}, all);
    SynchronizerParams p;
    p.clock = SynchronizerParams::Clock::FixedRate;
    p.period = efio::milliseconds(20);
    Synchronizer sync(source, p);
    const auto bundles = drain(sync);
    REQUIRE(bundles.size() >= 29);
    for (std::size_t k = 1; k < bundles.size(); ++k) CHECK(bundles[k].t - bundles[k - 1].t == p.period);
    checkBoundaries(std::vector<Bundle>(bundles.begin(), bundles.end() - 1));
    std::size_t n = 0;
    for (const auto& b : bundles) n += b.events.size();
    CHECK(n == all.events.size());
  }
  SECTION("event count") {
    MemorySource source({"memory"}, all);
    SynchronizerParams p;
    p.clock = SynchronizerParams::Clock::EventCount;
    p.events_per_tick = 5000;
    Synchronizer sync(source, p);
    const auto bundles = drain(sync);
    std::size_t n = 0;
    for (std::size_t k = 0; k + 1 < bundles.size(); ++k) {
      CHECK(bundles[k].events.size() >= 5000);  // equal timestamps may add a few
      CHECK(bundles[k].events.size() < 5010);
      CHECK(bundles[k].t == bundles[k].events.back().t);
    }
    for (const auto& b : bundles) n += b.events.size();
    CHECK(n == all.events.size());
  }
}

TEST_CASE("out-of-order samples are errors, or dropped and counted", "[synchronizer]") {
  efio::Batch all = sequence(0.3);
  std::swap(all.imu[100], all.imu[101]);
  {
    MemorySource source({"memory"}, all);
    Synchronizer sync(source);
    CHECK_THROWS_WITH(drain(sync), "memory: imu: sample at t = 0.099700000 s is not after the previous one at 0.100697000 s");
  }
  {
    MemorySource source({"memory"}, all);
    SynchronizerParams p;
    p.tolerate_disorder = true;
    Synchronizer sync(source, p);
    drain(sync);
    CHECK(sync.dropped().imu == 1);
  }
}

TEST_CASE("non-finite and absurd IMU samples are rejected and counted, never delivered", "[synchronizer]") {
  efio::Batch bad = sequence(0.3);
  bad.imu[50].gyro.y() = std::numeric_limits<double>::quiet_NaN();
  bad.imu[60].acc.x() = 1e6;  // m/s²: a corrupt sample, far beyond any MPU's 16 g
  bad.imu[70].gyro.z() = -41.0;  // rad/s, beyond the 40 rad/s bound
  MemorySource source({"memory"}, bad);
  Synchronizer sync(source);
  std::size_t delivered_beyond = 0, samples = 0;
  while (auto b = sync.next())
    for (const auto& s : b->imu) {
      ++samples;
      delivered_beyond += !s.acc.allFinite() || !s.gyro.allFinite() || s.acc.cwiseAbs().maxCoeff() > 200 ||
                          s.gyro.cwiseAbs().maxCoeff() > 40;
    }
  CHECK(delivered_beyond == 0);
  CHECK(samples > 250);
  CHECK(sync.dropped().invalid_imu == 3);
  CHECK(sync.dropped().imu == 0);
}

TEST_CASE("a synchronizer needs the stream it ticks on", "[synchronizer]") {
  efio::Batch all = sequence(0.2);
  all.frames.clear();
  MemorySource source({"no-frames"}, all);
  CHECK_THROWS_WITH(Synchronizer(source), "no-frames: no standard frames to synchronize on (use a fixed-rate or event-count clock)");
}
