# pong_surface: the smooth implicit surface every downstream stage uses (value, gradient, Hessian,
# normals, principal curvatures and directions, the eq. 12 sigma field), for density grids and for
# ground-truth meshes; level selection; the marching-cubes mesh; the convex decomposition.
# VTK, CGAL, Bullet's HACD and TBB stay inside the .cpp files.
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel FiltersCore)  # FiltersCore: flying edges, windowed sinc
find_path(HACD_INCLUDE_DIR hacdHACD.h PATH_SUFFIXES bullet/HACD REQUIRED)
find_library(HACD_LIBRARY HACD REQUIRED)  # Debian libbullet-extras-dev (Mamou's HACD, Real = double)
if(NOT TARGET HACD)
  add_library(HACD UNKNOWN IMPORTED)
  set_target_properties(HACD PROPERTIES IMPORTED_LOCATION ${HACD_LIBRARY}
                        INTERFACE_INCLUDE_DIRECTORIES ${HACD_INCLUDE_DIR})
endif()

add_library(pong_surface
  bspline_grid.cpp          # tricubic natural B-spline of a scalar grid, C2, linear extension outside
  curvature.cpp             # shape operator P H P / |g|, principal curvatures/directions, stable frames
  curvature_sigma.cpp       # eq. 12 and the always-valid variant
  implicit_surface.cpp      # the interface + analytic shapes (sphere, cylinder, plane)
  density_surface.cpp       # smoothed density grid -> s(x)
  mesh_sdf_surface.cpp      # ground truth: narrow-band exact SDF of a mesh + B-spline
  enclosed_voids.cpp        # filling the density's enclosed voids (the unobserved inside of a fit)
  level_selection.cpp       # user level, automatic level (silhouettes / gradient criterion)
  marching_cubes.cpp        # vtkFlyingEdges3D + cleaning + curvature PLY
  mesh_smoothing.cpp        # feature-preserving mesh denoising (VTK windowed sinc, CGAL, bilateral normals)
  support_plane.cpp         # cutting the field below the table plane a synthetic capture records
  unseen_space.cpp          # filling the empty points no camera can have seen (carving by the views' first hits)
  convex_decomposition.cpp  # HACD baseline + metrics
  column_winding.cpp        # inside test for grid points, one vertical ray per column (volume metrics)
  concavity_decomposition.cpp  # our decomposition: voxel cuts by Hausdorff-type concavity, merging
  extract.cpp               # the `surface extract` pipeline and surface loading
  mesh_compare.cpp          # Chamfer / normal error / F-score of a mesh against ground truth
  view_visibility.cpp       # which reference points a capture's views see (the compare's seen / unseen split)
)
target_include_directories(pong_surface PUBLIC ${PONG_SOURCE_ROOT})
target_link_libraries(pong_surface
  PUBLIC pong_reconstruct pong_datasets
  PRIVATE ${VTK_LIBRARIES} CGAL::CGAL HACD TBB::tbb pong_warnings)

# The `pong surface ...` subcommands.
add_library(pong_surface_commands commands.cpp)
target_link_libraries(pong_surface_commands PUBLIC pong_surface CLI11::CLI11 PRIVATE pong_warnings)
