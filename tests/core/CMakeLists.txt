pong_add_test(core_test SOURCES files_test.cpp json_io_test.cpp LIBS pong_core)
