pong_add_test(grasp_test SOURCES reference_test.cpp LIBS pong_grasp pong_core)
