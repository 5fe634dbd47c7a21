# pong_bench_execute: simulated seconds per wall second of the shaky pickup (hand + 1-piece and 16-piece
# objects, unperturbed and perturbed), one core; prints JSON. Uses the test grasp generator of tests/execute.
#   build/release/tools/bench/pong_bench_execute [--repeats 3]
if(TARGET pong_execute)
  add_executable(pong_bench_execute ${CMAKE_CURRENT_LIST_DIR}/execute_bench.cpp
                 ${PONG_SOURCE_ROOT}/tests/execute/test_grasps.cpp)
  target_include_directories(pong_bench_execute PRIVATE ${PONG_SOURCE_ROOT}/tests/execute)
  target_link_libraries(pong_bench_execute PRIVATE pong_execute pong_datasets pong_warnings)
endif()
