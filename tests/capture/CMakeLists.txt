# Capture tests: I/O and validation (io_tests.cmake), planning and rendering (render_tests.cmake).
include(${CMAKE_CURRENT_SOURCE_DIR}/io_tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/render_tests.cmake OPTIONAL)
