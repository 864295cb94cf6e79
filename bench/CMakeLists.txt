find_package(benchmark REQUIRED)

# Each harness is a plain Google Benchmark program: run it from the build tree, e.g.
#   build/release/bench/efio_bench_ecd_parser --benchmark_format=json
function(efio_add_benchmark name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE benchmark::benchmark ${ARGN})
  efio_target_warnings(${name})
endfunction()

efio_add_benchmark(efio_bench_ecd_parser ecd_event_parser.cpp efio::ecd)
efio_add_benchmark(efio_bench_simulator simulator.cpp efio::sim)
efio_add_benchmark(efio_bench_motion_compensation motion_compensation.cpp efio::core)
efio_add_benchmark(efio_bench_event_rate_scaling event_rate_scaling.cpp efio::core)
efio_add_benchmark(efio_bench_frontend_stages frontend_stages.cpp efio::core)
# Not a Google Benchmark: memory over a long looped run (docs/reliability.md).
add_executable(efio_long_run long_run.cpp)
target_link_libraries(efio_long_run PRIVATE efio::estimator efio::sim)
efio_target_warnings(efio_long_run)
