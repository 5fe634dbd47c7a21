# pong_core: the small foundation every stage uses (errors, atomic files, JSON, the mesh type).
add_library(pong_core
  core/files.cpp
  core/json_io.cpp
)
target_include_directories(pong_core PUBLIC ${PONG_SOURCE_ROOT})
target_link_libraries(pong_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE pong_warnings)

# pong_datasets: the object library (procedural objects, imports, ground-truth surfaces), mesh I/O.
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel FiltersCore)
# VTK, CGAL, TBB and assimp stay inside the .cpp files (mesher, vtk_mesh, cgal_mesh, mesh_check/ground_truth, mesh_io).
add_library(pong_datasets
  object.cpp
  builtin.cpp
  sdf.cpp
  texture.cpp
  mesher.cpp
  vtk_mesh.cpp
  mesh_check.cpp
  cgal_mesh.cpp
  ground_truth.cpp
  mesh_io.cpp
  import.cpp
)
target_include_directories(pong_datasets PUBLIC ${PONG_SOURCE_ROOT})
target_link_libraries(pong_datasets
  PUBLIC pong_core
  PRIVATE assimp::assimp CGAL::CGAL ${VTK_LIBRARIES} TBB::tbb pong_warnings)

# The `pong objects ...` subcommands.
add_library(pong_datasets_commands commands.cpp)
target_link_libraries(pong_datasets_commands PUBLIC pong_datasets CLI11::CLI11 PRIVATE pong_warnings)
