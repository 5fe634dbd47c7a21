# Capture I/O tests: transforms.json reading and writing (three layouts, round trips, axes, bad
# input), validation (check), undistortion against OpenCV's projection.
pong_add_test(capture_io_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/transforms_test.cpp ${CMAKE_CURRENT_LIST_DIR}/check_test.cpp
          ${CMAKE_CURRENT_LIST_DIR}/undistort_test.cpp ${CMAKE_CURRENT_LIST_DIR}/io_fixtures.cpp
  LIBS pong_capture GTest::gmock ${OpenCV_LIBS})
target_include_directories(capture_io_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# `pong capture check | info | undistort` end to end through the binary: a separate executable, so
# the library tests above build even when the `pong` link is broken by another stage.
pong_add_test(capture_io_cli_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/io_commands_test.cpp ${CMAKE_CURRENT_LIST_DIR}/io_fixtures.cpp
  LIBS pong_capture GTest::gmock)
add_dependencies(capture_io_cli_test pong)
