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
