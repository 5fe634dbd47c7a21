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
# The evaluation's Slurm path on a throwaway one-node Slurm on localhost (tools/eval/slurm/localhost.sh).
# It starts daemons as root, so it carries the label "slurm", which the release test preset excludes
# (`ctest --preset slurm` runs it), and exists only where Slurm and munge are installed.
find_program(PONG_SBATCH sbatch)
find_program(PONG_SLURMCTLD slurmctld PATHS /usr/sbin /sbin)
find_program(PONG_MUNGED munged PATHS /usr/sbin /sbin)
if(PONG_SBATCH AND PONG_SLURMCTLD AND PONG_MUNGED)
  add_executable(slurm_test slurm_test.cpp)
  target_link_libraries(slurm_test PRIVATE pong_core GTest::gtest GTest::gtest_main pong_warnings)
  target_compile_definitions(slurm_test PRIVATE PONG_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PONG_BINARY="${CMAKE_BINARY_DIR}/pong")
  add_dependencies(slurm_test pong)
  gtest_discover_tests(slurm_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS slurm TIMEOUT 300)
endif()
