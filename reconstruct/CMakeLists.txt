# pong_reconstruct: a density + diffuse colour voxel grid fitted to a capture with Ceres
# (L-BFGS by default, Levenberg-Marquardt/CGNR for comparison). Ceres, TBB and OpenCV stay private.
find_package(Ceres REQUIRED)
add_library(pong_reconstruct
  grid.cpp           # the grid, trilinear post-activation field, occupancy, parameter map
  volume_render.cpp  # ray marching forward + backward
  data.cpp           # decoding + checking the capture's views
  bounds.cpp         # bounding box: workspace, camera frusta, visual hull
  fit.cpp            # the Ceres problems, coarse to fine
  grid_io.cpp        # grid.npy + grid.json
  metrics.cpp        # PSNR, SSIM
  memory.cpp         # peak memory estimates
  render.cpp         # images, depth and opacity maps of a grid from any camera; evaluation
)
target_include_directories(pong_reconstruct PUBLIC ${PONG_SOURCE_ROOT})
target_link_libraries(pong_reconstruct
  PUBLIC pong_capture
  PRIVATE Ceres::ceres TBB::tbb ${OpenCV_LIBS} pong_warnings)
target_include_directories(pong_reconstruct SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# The `pong reconstruct ...` subcommands.
add_library(pong_reconstruct_commands commands.cpp)
target_link_libraries(pong_reconstruct_commands PUBLIC pong_reconstruct CLI11::CLI11 PRIVATE pong_warnings)
