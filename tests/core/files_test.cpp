#include "datasets/core/files.h"

#include <gtest/gtest.h>

#include "datasets/core/error.h"

namespace pong {
namespace {

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("pong_core_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(Files, AtomicWriteCreatesParentsAndReplaces) {
  const fs::path d = fresh_dir("atomic");
  const fs::path f = d / "a" / "b.txt";
  write_file_atomic(f, "one");
  EXPECT_EQ(read_file(f), "one");
  write_file_atomic(f, "two");
  EXPECT_EQ(read_file(f), "two");
  // No temporary files are left behind.
  int n = 0;
  for (auto& e : fs::directory_iterator(d / "a")) { (void)e; ++n; }
  EXPECT_EQ(n, 1);
  fs::remove_all(d);
}

TEST(Files, ReadMissingFileNamesThePath) {
  try {
    read_file("/nonexistent/pong/file.json");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/pong/file.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos);
  }
}

TEST(Files, StagingDirCommitReplacesWholeFolder) {
  const fs::path d = fresh_dir("staging");
  const fs::path out = d / "out";
  fs::create_directories(out);
  write_file_atomic(out / "old.txt", "old");
  {
    StagingDir s(out);
    write_file_atomic(s.path() / "new.txt", "new");
    EXPECT_TRUE(fs::exists(out / "old.txt"));  // the earlier result stays until commit
    s.commit();
  }
  EXPECT_FALSE(fs::exists(out / "old.txt"));
  EXPECT_EQ(read_file(out / "new.txt"), "new");
  fs::remove_all(d);
}

TEST(Files, StagingDirWithoutCommitLeavesEarlierResult) {
  const fs::path d = fresh_dir("abort");
  const fs::path out = d / "out";
  fs::create_directories(out);
  write_file_atomic(out / "old.txt", "old");
  try {
    StagingDir s(out);
    write_file_atomic(s.path() / "partial.txt", "partial");
    throw InputError("something failed half-way");
  } catch (const InputError&) {
  }
  EXPECT_EQ(read_file(out / "old.txt"), "old");
  int n = 0;
  for (auto& e : fs::directory_iterator(d)) { (void)e; ++n; }
  EXPECT_EQ(n, 1) << "the staging folder must be removed";
  fs::remove_all(d);
}

}  // namespace
}  // namespace pong

// tests/test_main.cpp: every test binary runs with a scratch folder of its own as the temporary
// folder (removed when the tests pass), so the folders the tests make do not pile up in /tmp.
TEST(TestMain, TemporaryFolderIsThisProcessScratch) {
  const std::filesystem::path t = std::filesystem::temp_directory_path();
  EXPECT_EQ(t.filename().string(), "pong_test_" + std::to_string(::getpid()));
  EXPECT_TRUE(std::filesystem::is_directory(t));
}
