// The part of each frame's work that sees every event, against the event rate (1, 3, 10,
// 30 M events/s) and the sensor size (240x180 to 1280x720): the synchronizer bundling the
// events of a 24 Hz frame, the estimator's event buffer (1 M events), the no-motion
// detector's 20 ms rate, the N = 15 000 window and its motion-compensated event frame,
// as Estimator::process does them. The frontends and the backend work on that event
// frame whatever the rate. Per frame, and per event, from one pass over 0.25 s of random
// events (a 1 kHz IMU turning at 2 rad/s), so the fixed and the per-event costs can be
// told apart; docs/performance.md has the table.
#include <benchmark/benchmark.h>

#include <array>
#include <random>

#include "efio/core/event_buffer.hpp"
#include "efio/core/memory_source.hpp"
#include "efio/core/synchronizer.hpp"
#include "efio/events/depth.hpp"
#include "efio/events/event_frame.hpp"
#include "efio/events/window.hpp"

namespace {

constexpr double kSeconds = 0.25;
constexpr efio::Duration kFramePeriod = 41'666'667;  // 24 Hz
constexpr std::array<std::array<int, 2>, 4> kSensors{{{240, 180}, {346, 260}, {640, 480}, {1280, 720}}};

efio::Batch recording(double rate, int width, int height) {
  efio::Batch b;
  std::mt19937 rng(7);
  const auto n = static_cast<std::size_t>(rate * kSeconds);
  b.events.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    b.events[i] = {static_cast<efio::Timestamp>(static_cast<double>(i) / rate * 1e9), static_cast<std::uint16_t>(rng() % width),
                   static_cast<std::uint16_t>(rng() % height), (rng() & 1) != 0};
  for (efio::Timestamp t = 0; t <= efio::secondsToNs(kSeconds) + efio::milliseconds(1); t += efio::milliseconds(1))
    b.imu.push_back({t, Eigen::Vector3d(0, 0, 9.81), Eigen::Vector3d(0.3, -1.0, 1.7).normalized() * 2.0});
  return b;
}

void BM_EventPathPerFrame(benchmark::State& state) {
  const double rate = 1e6 * static_cast<double>(state.range(0));
  const auto [width, height] = kSensors[static_cast<std::size_t>(state.range(1))];
  const efio::camera::Camera cam(width, height, 0.83 * width, 0.83 * width, 0.5 * width, 0.5 * height);
  const efio::Batch all = recording(rate, width, height);
  efio::imu::NavState start;
  const auto body = efio::imu::WindowMotion::integrate(start, all.imu);
  const efio::events::FixedCountWindow window;
  const efio::events::EventRateGate gate;
  const efio::events::ConstantDepth depth;
  efio::events::EventFrameRenderer renderer(cam);
  efio::EventBuffer buffer(1'000'000);  // the estimator's
  cv::Mat frame, image;
  std::size_t frames = 0;
  double still = 0;
  for (auto _ : state) {
    state.PauseTiming();
    efio::MemorySource source(efio::SourceInfo{"random"}, all);
    efio::SynchronizerParams sp;
    sp.clock = efio::SynchronizerParams::Clock::FixedRate;
    sp.period = kFramePeriod;
    efio::Synchronizer sync(source, sp);
    buffer = efio::EventBuffer(1'000'000);
    state.ResumeTiming();
    while (auto b = sync.next()) {
      buffer.push(b->events);
      const auto events = window.select(buffer, b->t);
      if (!events.empty()) {
        const efio::events::ImuCameraMotion motion(body, efio::SE3(), b->t);
        renderer.renderFast(events, motion, depth.inverseDepth(), frame);
        efio::events::toImage8(frame, image);
      }
      still += gate.isStill(buffer, b->t);
      ++frames;
    }
    benchmark::DoNotOptimize(image.data);
  }
  benchmark::DoNotOptimize(still);
  const double per_iteration = static_cast<double>(frames) / static_cast<double>(state.iterations());
  const auto kTimePer = benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert;
  state.counters["per_frame"] = benchmark::Counter(per_iteration, kTimePer);  // seconds
  state.counters["per_event"] = benchmark::Counter(static_cast<double>(all.events.size()), kTimePer);
  state.counters["events_per_frame"] = rate * efio::nsToSeconds(kFramePeriod);
  state.counters["buffer_MB"] = static_cast<double>(buffer.allocated() * sizeof(efio::Event)) / (1 << 20);
}

}  // namespace

BENCHMARK(BM_EventPathPerFrame)
    ->ArgNames({"Mev_s", "sensor"})
    ->ArgsProduct({{1, 3, 10, 30}, {0, 1, 2, 3}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_MAIN();
