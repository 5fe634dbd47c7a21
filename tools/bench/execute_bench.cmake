# pong_bench_execute: simulated seconds per wall / CPU second of the pickup simulation's stepping loop (hand +
# 1-piece and 16-piece test spheres, or the ranks of a grasp file), unperturbed and perturbed, one core, model
# variants alternated per repeat; prints JSON. Uses the test grasp generator of tests/execute.
#   build/release/tools/bench/pong_bench_execute [--repeats 3] [--variants baseline,full_hulls,default] [--profile]
#   build/release/tools/bench/pong_bench_execute --grasps DIR/grasps.json --ranks 4 --mass-kg 0.0701
#   build/release/tools/bench/pong_bench_execute --grasps DIR/grasps.json --pieces DIR/hulls --ranks 4 --mass-kg 0.0701 \
#       --variants hand,arm_hand --repeats 2      (hand-only vs arm + hand simulation, alternated)
#   build/release/tools/bench/pong_bench_execute --piece-report DIR/hulls     (what bounding_hull does per piece)
if(TARGET pong_execute)
  add_executable(pong_bench_execute ${CMAKE_CURRENT_LIST_DIR}/execute_bench.cpp
                 ${PONG_SOURCE_ROOT}/tests/execute/test_grasps.cpp)
  target_include_directories(pong_bench_execute PRIVATE ${PONG_SOURCE_ROOT}/tests/execute)
  target_link_libraries(pong_bench_execute PRIVATE pong_execute pong_datasets pong_warnings)
endif()
