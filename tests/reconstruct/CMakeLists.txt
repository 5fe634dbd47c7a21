# Reconstruct tests: renderer gradients, grid I/O, fit quality/determinism, bad inputs, the binary.
pong_add_test(reconstruct_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fixtures.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/render_test.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/grid_io_test.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/fit_test.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_test.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/binary_test.cpp
  LIBS pong_reconstruct)
