pong_add_test(surface_test
  SOURCES
    curvature_test.cpp
    density_surface_test.cpp
    mesh_test.cpp
    cli_test.cpp
    enclosed_voids_test.cpp
    support_plane_test.cpp
    unseen_space_test.cpp
  LIBS pong_surface pong_capture)
if(TARGET pong)
  add_dependencies(surface_test pong)
endif()

# Chamfer / normal error / F-score of a mesh against ground truth.
pong_add_test(mesh_compare_test
  SOURCES mesh_compare_test.cpp ${PROJECT_SOURCE_DIR}/tests/capture/test_meshes.cpp
  LIBS pong_surface)

# The convex decompositions (ours and the HACD baseline); runs `pong surface decompose` (PONG_BINARY).
pong_add_test(decomposition_test
  SOURCES decomposition_test.cpp
  LIBS pong_surface)
if(TARGET pong)
  add_dependencies(decomposition_test pong)
endif()

# Mesh denoising (windowed sinc, CGAL, bilateral normal filtering) on a noisy sphere and cube.
pong_add_test(mesh_smoothing_test
  SOURCES mesh_smoothing_test.cpp
  LIBS pong_surface TBB::tbb)
