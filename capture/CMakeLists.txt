# pong_capture: cameras, transforms.json I/O, validation, undistortion, capture planning and the
# synthetic renderer (Embree). Depends on pong_datasets (objects to render).
add_library(pong_capture
  image.cpp          # plain image types, PNG/JPEG I/O
  transforms.cpp     # read/write transforms.json (nerfstudio, instant-ngp, Blender layouts)
  check.cpp          # inspect a capture, report every problem
  undistort.cpp      # OpenCV undistortion of distorted captures
  plan.cpp           # viewpoint planning (rings on a sphere/hemisphere, look-at)
  renderer.cpp       # Embree ray tracer: RGB, mask, depth, normals
  synthetic.cpp      # synthetic capture of a dataset object from a plan
)
target_include_directories(pong_capture PUBLIC ${PONG_SOURCE_ROOT})
target_link_libraries(pong_capture
  PUBLIC pong_core pong_datasets
  PRIVATE ${OpenCV_LIBS} embree TBB::tbb pong_warnings)
target_include_directories(pong_capture SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# The `pong capture ...` subcommands: a thin layer over the library.
add_library(pong_capture_commands commands.cpp io_commands.cpp)
target_link_libraries(pong_capture_commands PUBLIC pong_capture CLI11::CLI11 PRIVATE pong_warnings)
