pong_add_test(surface_test
  SOURCES
    curvature_test.cpp
    density_surface_test.cpp
    mesh_test.cpp
    cli_test.cpp
  LIBS pong_surface pong_capture)
if(TARGET pong)
  add_dependencies(surface_test pong)
endif()

# The convex decompositions (ours and the HACD baseline); runs `pong surface decompose` (PONG_BINARY).
pong_add_test(decomposition_test
  SOURCES decomposition_test.cpp
  LIBS pong_surface)
if(TARGET pong)
  add_dependencies(decomposition_test pong)
endif()
