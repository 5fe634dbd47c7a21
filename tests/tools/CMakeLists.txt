# End-to-end tests of the `pong` binary: commands, the run driver, the dataset generator, bad input;
# the run report (headless chromium); the Snakemake evaluation workflow (tools/eval).
pong_add_test(tools_test SOURCES driver_test.cpp dataset_test.cpp LIBS pong_driver pong_dataset_generator)
add_dependencies(tools_test pong)
# Which late stages this build has: the driver refuses the others, and the tests check both ways.
if(TARGET pong_execute)
  target_compile_definitions(tools_test PRIVATE PONG_HAVE_EXECUTE=1)
endif()
pong_add_test(report_test SOURCES report_test.cpp LIBS pong_driver)
add_dependencies(report_test pong)
pong_add_test(eval_test SOURCES eval_test.cpp LIBS pong_core)
target_compile_definitions(eval_test PRIVATE PONG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(eval_test pong)
