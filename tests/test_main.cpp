// The entry point of every test binary (in place of gtest_main): the tests run with a scratch folder
// of their own as the temporary folder, removed when they pass.
//
// Why: tests make folders under std::filesystem::temp_directory_path() (fixtures cached per process,
// inputs for the stage commands, simulation outputs); several of them are never removed, and ctest runs
// every test in a process of its own, so a suite run used to leave hundreds of folders in /tmp. Setting
// TMPDIR before the first test makes temp_directory_path() (and every `pong` command a test starts,
// which inherits the environment) use /tmp/pong_test_<pid>; one remove_all at the end cleans all of it.
// A failing run keeps the folder and prints where it is (PONG_KEEP_TEST_DIRS=1 keeps it always).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  std::error_code ec;
  const fs::path scratch = fs::temp_directory_path() / ("pong_test_" + std::to_string(::getpid()));
  fs::remove_all(scratch, ec);
  if (!fs::create_directories(scratch, ec) || ::setenv("TMPDIR", scratch.c_str(), 1) != 0) {
    std::fprintf(stderr, "test main: cannot make the scratch folder %s\n", scratch.c_str());
    return 1;
  }
  const int rc = RUN_ALL_TESTS();
  if (rc == 0 && std::getenv("PONG_KEEP_TEST_DIRS") == nullptr)
    fs::remove_all(scratch, ec);
  else
    std::fprintf(stderr, "test scratch folder kept: %s\n", scratch.c_str());
  return rc;
}
