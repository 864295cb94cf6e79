// Events/s of motion-compensated event frames, against the memory-streaming bound and plain
// accumulation, in the same run: N = 15 000 (the paper's window) and N = 10^6 events.
// The motion is an IMU-integrated window at 4 rad/s and 1 m/s (the ECD's fastest), the
// camera the DAVIS-IJRR17 one with its radtan distortion.
#include <benchmark/benchmark.h>

#include <random>

#include "efio/camera/davis_ijrr17.hpp"
#include "efio/events/event_frame.hpp"

namespace {

constexpr double kEventRate = 1e6;  // events/s, so the window lasts N µs

struct Fixture {
  efio::EventArray events;
  efio::imu::WindowMotion body;
  efio::SE3 T_B_C;
  efio::Timestamp t_ref;

  explicit Fixture(std::size_t n) {
    std::mt19937 rng(5);
    const auto span = static_cast<efio::Duration>(static_cast<double>(n) / kEventRate * 1e9);
    for (std::size_t i = 0; i < n; ++i)
      events.push_back({static_cast<efio::Timestamp>(i) * span / static_cast<efio::Timestamp>(n), static_cast<std::uint16_t>(rng() % 240),
                        static_cast<std::uint16_t>(rng() % 180), (rng() & 1) != 0});
    t_ref = events.back().t;
    // 1 kHz IMU over the window: 4 rad/s about a tilted axis while moving at 1 m/s.
    std::vector<efio::ImuSample> imu;
    for (efio::Timestamp t = 0; t <= t_ref + efio::milliseconds(1); t += efio::milliseconds(1))
      imu.push_back({t, Eigen::Vector3d(0, 0, 9.81), Eigen::Vector3d(2.0, -3.0, 1.7).normalized() * 4.0});
    efio::imu::NavState start;
    start.v_W = Eigen::Vector3d(1.0, 0.0, 0.0);
    body = efio::imu::WindowMotion::integrate(start, imu);
  }
};

Fixture& fixture(std::size_t n) {
  static Fixture small(15000), large(1'000'000);
  return n == 15000 ? small : large;
}

void BM_StreamingBound(benchmark::State& state) {
  const auto& f = fixture(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    std::int64_t sum = 0;
    for (const auto& e : f.events) sum += e.t + e.x + e.y + e.polarity;
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * f.events.size()));
}

void BM_PlainAccumulation(benchmark::State& state) {
  const auto& f = fixture(static_cast<std::size_t>(state.range(0)));
  efio::events::EventFrameRenderer renderer(efio::camera::davisIjrr17());
  cv::Mat frame;
  for (auto _ : state) {
    renderer.accumulate(f.events, frame);
    benchmark::DoNotOptimize(frame.data);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * f.events.size()));
}

template <bool Exact>
void BM_Compensated(benchmark::State& state) {
  const auto& f = fixture(static_cast<std::size_t>(state.range(0)));
  efio::events::EventFrameRenderer renderer(efio::camera::davisIjrr17());
  const efio::events::ImuCameraMotion motion(f.body, f.T_B_C, f.t_ref);
  const efio::events::ConstantDepth depth({2.0});
  cv::Mat frame;
  for (auto _ : state) {
    if constexpr (Exact) {
      renderer.renderExact(f.events, motion, depth.inverseDepth(), frame);
    } else {
      renderer.renderFast(f.events, motion, depth.inverseDepth(), frame);
    }
    benchmark::DoNotOptimize(frame.data);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * f.events.size()));
  if constexpr (!Exact) {  // accuracy of the fast path against the exact one, same events
    const auto fast = renderer.warpedPositions(f.events, motion, depth.inverseDepth(), false);
    const auto exact = renderer.warpedPositions(f.events, motion, depth.inverseDepth(), true);
    double sum = 0;
    std::size_t n = 0;
    const efio::camera::Camera cam = efio::camera::davisIjrr17();
    for (std::size_t i = 0; i < fast.size(); ++i)  // events that stay in the image
      if (fast[i].allFinite() && exact[i].allFinite() && cam.isInside(exact[i].cast<double>())) {
        sum += (fast[i] - exact[i]).norm();
        ++n;
      }
    state.counters["mean_px_from_exact"] = n ? sum / static_cast<double>(n) : 0.0;
  }
}

}  // namespace

BENCHMARK(BM_StreamingBound)->Arg(15000)->Arg(1'000'000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlainAccumulation)->Arg(15000)->Arg(1'000'000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Compensated<false>)->Name("BM_FastPath")->Arg(15000)->Arg(1'000'000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Compensated<true>)->Name("BM_ExactPath")->Arg(15000)->Arg(1'000'000)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
