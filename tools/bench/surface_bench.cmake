# pong_bench_surface: marching cubes + cleaning at 128^3 and 256^3, implicit-surface queries, and the
# convex decomposition (HACD baseline and ours, per builtin object) with its metrics as counters (Google Benchmark, JSON output):
#   pong_bench_surface --benchmark_format=json --benchmark_out=surface.json
if(TARGET pong_surface)
  add_executable(pong_bench_surface ${CMAKE_CURRENT_LIST_DIR}/surface_bench.cpp)
  target_link_libraries(pong_bench_surface PRIVATE pong_surface benchmark::benchmark TBB::tbb pong_warnings)
endif()

# pong_bench_surface_accuracy: the error against ground truth split by cause (level bias, bumps,
# visibility, curvature) for reconstructed runs, and the ground-truth-density floor (JSON on stdout):
#   pong_bench_surface_accuracy teacup=X/teacup camera=X/camera ...
if(TARGET pong_surface)
  add_executable(pong_bench_surface_accuracy ${CMAKE_CURRENT_LIST_DIR}/surface_accuracy.cpp)
  target_link_libraries(pong_bench_surface_accuracy PRIVATE pong_surface pong_capture TBB::tbb pong_warnings)
endif()
# pong_decomp_diag: one decomposition of a builtin object with stage times, process CPU, metrics and
# every piece's outside distance (JSON on stdout; a dev tool, see its header):
#   pong_decomp_diag tape_dispenser 2000 [--directions 1024] [--cache DIR]
if(TARGET pong_surface)
  add_executable(pong_decomp_diag ${CMAKE_CURRENT_LIST_DIR}/decomp_diag.cpp)
  target_link_libraries(pong_decomp_diag PRIVATE pong_surface pong_warnings)
endif()
