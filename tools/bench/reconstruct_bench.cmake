# pong_bench_reconstruct: L-BFGS vs LM-CGNR on the same data, and the per-object fit table (prints JSON).
#   pong_bench_reconstruct solvers <capture> [--cells 64] [--budget-s 40] [--rays 16384]
#   pong_bench_reconstruct objects <work dir> [--objects a,b,...] [--views 64] [--size 200] [--fit-name fit] [-- <fit options>]
if(TARGET pong_reconstruct)
  add_executable(pong_bench_reconstruct ${CMAKE_CURRENT_LIST_DIR}/reconstruct_bench.cpp)
  target_link_libraries(pong_bench_reconstruct PRIVATE pong_reconstruct pong_warnings)
  target_compile_definitions(pong_bench_reconstruct PRIVATE PONG_BINARY="${CMAKE_BINARY_DIR}/pong")
  add_dependencies(pong_bench_reconstruct pong)
endif()
