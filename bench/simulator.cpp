// Speed of the simulator: one render of each built-in scene, and generating a whole
// sequence (events + frames + IMU) per simulated second.
#include <benchmark/benchmark.h>

#include <vector>

#include "efio/plugins/sim/simulator.hpp"

namespace {

void BM_Render(benchmark::State& state, const char* scene_name) {
  const efio::sim::Scene scene = efio::sim::builtinScene(scene_name);
  const auto rig = efio::sim::defaultSimRig();
  const efio::sim::Renderer renderer(scene, rig.cameras.front().camera);
  std::vector<float> image(240 * 180);
  const efio::SE3 T_W_C = scene.startCameraPose();
  for (auto _ : state) {
    renderer.render(T_W_C, 1.0, false, image.data());
    benchmark::DoNotOptimize(image.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * image.size()));  // pixels/s
}

// Generates `seconds` of a 6-DoF sequence after its still start; reports simulated
// seconds per second and events per second of the output.
void BM_Generate(benchmark::State& state, const char* scene_name) {
  std::size_t events = 0;
  double simulated = 0;
  for (auto _ : state) {
    efio::sim::SimParams p;
    p.scene = scene_name;
    p.trajectory.static_duration = 0.2;
    p.trajectory.ramp_duration = 0.2;
    p.trajectory.duration = 1.2;
    p.trajectory.start_amplitude = 1.0;  // full speed: the end of a 15 s sequence
    efio::sim::SimSource sim(p);
    while (auto b = sim.next()) events += b->events.size();
    simulated += 1.2;
  }
  state.counters["sim_s_per_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["events_per_sim_s"] = static_cast<double>(events) / simulated;
}

}  // namespace

BENCHMARK_CAPTURE(BM_Render, poster, "poster")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Render, boxes, "boxes")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Render, shapes, "shapes")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Generate, poster, "poster")->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Generate, boxes, "boxes")->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_MAIN();
