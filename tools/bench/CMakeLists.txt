# Benchmarks: one executable per stage, Google Benchmark, JSON output with
#   build/release/tools/bench/pong_bench_<stage> --benchmark_format=json --benchmark_out=<file>
find_package(benchmark REQUIRED)
foreach(stage capture grasp reconstruct surface execute robot synthesis)
  include(${CMAKE_CURRENT_SOURCE_DIR}/${stage}_bench.cmake OPTIONAL)
endforeach()
