# pong_driver: the end-to-end driver (stages into one run directory) and the run report.
add_library(pong_driver driver.cpp driver_stages.cpp report.cpp)
target_include_directories(pong_driver PUBLIC ${PONG_SOURCE_ROOT})
target_include_directories(pong_driver SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(pong_driver PUBLIC pong_capture pong_datasets PRIVATE ${OpenCV_LIBS} pong_warnings)
# The driver runs the stages in-process through their libraries (tools/driver_stages.cpp picks up
# grasp/synthesis_stage.h and execute/execute_stage.h by __has_include when they exist).
foreach(stage reconstruct surface grasp execute)
  # The grasp stage's entry point (grasp/synthesis_stage.h) lives in pong_synthesis.
  set(lib pong_${stage})
  if(stage STREQUAL "grasp")
    set(lib pong_synthesis)
  endif()
  if(TARGET ${lib})
    target_link_libraries(pong_driver PUBLIC ${lib})
    string(TOUPPER ${stage} STAGE)
    target_compile_definitions(pong_driver PRIVATE PONG_DRIVER_LINKS_${STAGE}=1)
  endif()
endforeach()
if(TARGET pong_grasp)
  target_link_libraries(pong_driver PUBLIC pong_grasp)
endif()

add_executable(pong pong_main.cpp commands.cpp run_command.cpp)
target_link_libraries(pong PRIVATE pong_datasets_commands pong_capture_commands pong_dataset_commands pong_driver CLI11::CLI11 pong_warnings)
# Later stages register their commands when their libraries exist.
foreach(stage reconstruct surface grasp execute)
  if(TARGET pong_${stage}_commands)
    target_link_libraries(pong PRIVATE pong_${stage}_commands)
    string(TOUPPER ${stage} STAGE)
    target_compile_definitions(pong PRIVATE PONG_WITH_${STAGE}=1)
  endif()
endforeach()
# The binary sits at the top of the build folder: build/release/pong
set_target_properties(pong PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

if(PONG_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
