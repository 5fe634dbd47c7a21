# Tests of the object library (datasets/). Most build objects at coarse resolutions; the default
# resolutions are exercised once in builtin_test (triangle counts).
pong_add_test(datasets_test
  SOURCES
    test_util.cpp
    sdf_test.cpp
    builtin_test.cpp
    object_io_test.cpp
    import_test.cpp
    ground_truth_test.cpp
    commands_test.cpp
  LIBS pong_datasets)
# ground_truth_test compares against CGAL's Side_of_triangle_mesh; builtin_test limits TBB to one thread.
target_link_libraries(datasets_test PRIVATE CGAL::CGAL TBB::tbb)
# commands_test runs the `pong` binary (PONG_BINARY).
if(TARGET pong)
  add_dependencies(datasets_test pong)
endif()
