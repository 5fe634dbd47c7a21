# pong: a perception-to-grasp pipeline for dexterous hands (PONG, Li, Culbertson & Ames).
# One library per stage; downstream stages depend only on upstream ones:
#   pong_core (datasets/core) <- pong_datasets <- pong_capture <- pong_reconstruct <- pong_surface
#   <- pong_grasp <- pong_execute; the `pong` executable (tools/) is a thin layer of subcommands.
cmake_minimum_required(VERSION 3.25)
# C is enabled because VTK's MPI target (pulled by VTK/PCL configs) needs MPI::MPI_C.
project(pong VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PONG_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PONG_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(PONG_SANITIZE "Build with AddressSanitizer and UBSan" OFF)

if(PONG_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Eigen stops trusting glibc's 16-byte malloc alignment under ASan (Memory.h tests __SANITIZE_ADDRESS__) and
  # offsets its blocks by hand, while Debian's libompl (built without ASan) frees the same Eigen blocks with
  # plain free(): the executable's Eigen instantiations interpose on the library's, and ASan reported a
  # bad-free in ompl::base::RealVectorRandomLinearProjectionEvaluator's destructor (session 11). ASan's malloc
  # is 16-byte aligned on x86-64, so keep the libraries' setting.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

# Common warnings for project targets (not for third-party headers, which are SYSTEM includes).
add_library(pong_warnings INTERFACE)
target_compile_options(pong_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter)

# ---- Dependencies (Debian 12 packages; installed by tools/setup.sh) ----
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(spdlog REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)
find_package(CGAL REQUIRED)

# Every include is rooted at the top of the tree: #include "capture/transforms.h".
set(PONG_SOURCE_ROOT ${PROJECT_SOURCE_DIR})

add_subdirectory(datasets)
add_subdirectory(capture)
add_subdirectory(datasets/generator)  # composes datasets + capture
foreach(stage reconstruct surface grasp execute)
  string(TOUPPER ${stage} STAGE)
  option(PONG_ENABLE_${STAGE} "Build the ${stage} stage" ON)
  if(PONG_ENABLE_${STAGE} AND EXISTS ${PROJECT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
add_subdirectory(tools)

if(PONG_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
