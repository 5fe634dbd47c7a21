pong_add_test(capture_render_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/plan_test.cpp ${CMAKE_CURRENT_LIST_DIR}/renderer_test.cpp
          ${CMAKE_CURRENT_LIST_DIR}/synthetic_test.cpp ${CMAKE_CURRENT_LIST_DIR}/test_meshes.cpp
  LIBS pong_capture TBB::tbb)
