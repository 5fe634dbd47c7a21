# pong_bench_robot: robot model benchmarks (single-threaded): FK and Jacobians (ours vs KDL), collision
# distances of the hand near a 16-piece object, fingertip IK. Run:
#   build/release/tools/bench/pong_bench_robot --benchmark_format=json --benchmark_out=robot_bench.json
if(TARGET pong_robot)
  find_library(PONG_BENCH_KDL_PARSER_LIBRARY NAMES kdl_parser REQUIRED)
  find_library(PONG_BENCH_OROCOS_KDL_LIBRARY NAMES orocos-kdl REQUIRED)
  add_executable(pong_bench_robot ${CMAKE_CURRENT_SOURCE_DIR}/robot_bench.cpp)
  target_link_libraries(pong_bench_robot PRIVATE pong_robot ${PONG_BENCH_KDL_PARSER_LIBRARY}
    ${PONG_BENCH_OROCOS_KDL_LIBRARY} benchmark::benchmark pong_warnings)
endif()
