# Capture I/O tests: transforms.json reading and writing (three layouts, round trips, axes, bad
# input), validation (check), undistortion against OpenCV's projection, and the `pong capture
# check | info | undistort` commands through the binary (hence the dependency on `pong`).
pong_add_test(capture_io_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/transforms_test.cpp ${CMAKE_CURRENT_LIST_DIR}/check_test.cpp
          ${CMAKE_CURRENT_LIST_DIR}/undistort_test.cpp ${CMAKE_CURRENT_LIST_DIR}/io_fixtures.cpp
  LIBS pong_capture GTest::gmock ${OpenCV_LIBS})
target_include_directories(capture_io_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_dependencies(capture_io_test pong)
