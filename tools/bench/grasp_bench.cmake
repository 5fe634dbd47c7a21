# pong_bench_grasp: grasp-metric benchmarks (single-threaded). The source lives with the library
# (grasp/bench/grasp_bench.cpp). Run:
#   build/release/tools/bench/pong_bench_grasp --benchmark_format=json --benchmark_out=grasp_bench.json
if(TARGET pong_grasp)
  add_executable(pong_bench_grasp ${PONG_SOURCE_ROOT}/grasp/bench/grasp_bench.cpp)
  target_link_libraries(pong_bench_grasp PRIVATE pong_grasp benchmark::benchmark pong_warnings)
endif()
