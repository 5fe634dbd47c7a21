# Tests mirror the stage folders: tests/<stage>/<file>_test.cpp tests <stage>/<file>.{h,cpp}.
# pong_add_test(<name> SOURCES ... LIBS ...) builds one GoogleTest binary and registers its tests.
# Tests may read fixtures under tests/data and write only under their own temporary folders: every
# binary's main (test_main.cpp) points TMPDIR at a scratch folder of its own and removes it on success.
# Test code is compiled at -O1 in the optimised builds: the code under test (the stage libraries) keeps
# the build's -O2. All test files at -j2: 373 s at -O2, 305 s at -O1 (README Tests), about 68 s off a
# clean build, which has to fit with the tests in the 20 min budget. GCC takes the last -O.
add_compile_options($<$<CONFIG:RelWithDebInfo,Release>:-O1>)

add_library(pong_test_main STATIC test_main.cpp)
target_link_libraries(pong_test_main PUBLIC GTest::gtest PRIVATE pong_warnings)

function(pong_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} pong_test_main GTest::gtest pong_warnings)
  target_compile_definitions(${name} PRIVATE
    PONG_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data"
    PONG_BINARY="${CMAKE_BINARY_DIR}/pong")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

foreach(dir core datasets capture reconstruct surface grasp execute tools)
  # A stage's tests are built when the stage is (see PONG_ENABLE_<STAGE> in the top-level file).
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt
     AND (TARGET pong_${dir} OR dir STREQUAL "core" OR dir STREQUAL "tools"))
    add_subdirectory(${dir})
  endif()
endforeach()
