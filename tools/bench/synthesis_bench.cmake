# pong_bench_synthesis: grasp synthesis on the dataset objects (ground-truth surfaces): feasibility,
# median time per feasible grasp, curvature at the contacts of PONG vs min-weight grasps (JSON).
if(TARGET pong_synthesis)
  add_executable(pong_bench_synthesis ${CMAKE_CURRENT_LIST_DIR}/synthesis_bench.cpp)
  target_link_libraries(pong_bench_synthesis PRIVATE pong_synthesis pong_surface pong_datasets pong_warnings)
endif()
