// End-to-end through the `pong` binary: objects make / import / info / list --help, and bad input.
#include <gtest/gtest.h>

#include "datasets/mesh_io.h"
#include "datasets/object.h"
#include "test_util.h"

namespace pong::datasets {
namespace {

const std::string kPong = PONG_BINARY;

class Commands : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kPong)) GTEST_SKIP() << kPong << " not built";
  }
};

TEST_F(Commands, MakeWritesObjectFolders) {
  const fs::path d = test::fresh_dir("cmd_make");
  std::string out;
  ASSERT_EQ(test::run(kPong + " objects make sphere --out " + d.string() + " --resolution 32", &out), 0) << out;
  EXPECT_NE(out.find("wrote " + (d / "sphere").string()), std::string::npos) << out;
  const Object o = load_object(d / "sphere");
  EXPECT_EQ(o.name, "sphere");
  EXPECT_EQ(o.provenance.at("resolution"), 32);
  out.clear();
  ASSERT_EQ(test::run(kPong + " objects info " + (d / "sphere").string(), &out), 0) << out;
  EXPECT_NE(out.find("watertight:  yes"), std::string::npos) << out;
  // Unknown object: one-line error listing the builtins, exit code 2, nothing written.
  out.clear();
  EXPECT_EQ(test::run(kPong + " objects make teapot --out " + d.string(), &out), 2);
  EXPECT_NE(out.find("unknown builtin object 'teapot'"), std::string::npos) << out;
  EXPECT_NE(out.find("tape_dispenser"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(d / "teapot"));
  fs::remove_all(d);
}

TEST_F(Commands, ImportAndBadImport) {
  const fs::path d = test::fresh_dir("cmd_import");
  write_stl(test::cube_mesh(30.0), d / "cube.stl");
  write_obj(test::open_box_mesh(3.0), d / "open.obj");
  std::string out;
  ASSERT_EQ(test::run(kPong + " objects import " + (d / "cube.stl").string() + " --out " + (d / "cube").string() +
                          " --units mm --name block",
                      &out),
            0)
      << out;
  const Object o = load_object(d / "cube");
  EXPECT_EQ(o.name, "block");
  EXPECT_NEAR((o.mesh.bbox_max() - o.mesh.bbox_min()).maxCoeff(), 0.03, 1e-7);
  // The open box is refused: exit code 2, one line naming the file and the problem, no folder.
  out.clear();
  EXPECT_EQ(test::run(kPong + " objects import " + (d / "open.obj").string() + " --out " + (d / "open").string() +
                          " --units cm",
                      &out),
            2);
  EXPECT_NE(out.find((d / "open.obj").string() + ": not watertight: 4 open boundary edges"), std::string::npos) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  EXPECT_FALSE(fs::exists(d / "open"));
  // A failed import over an earlier folder leaves it as it was.
  out.clear();
  EXPECT_EQ(test::run(kPong + " objects import " + (d / "open.obj").string() + " --out " + (d / "cube").string() +
                          " --units cm",
                      &out),
            2);
  EXPECT_EQ(load_object(d / "cube").name, "block");
  // No scale given.
  out.clear();
  EXPECT_EQ(test::run(kPong + " objects import " + (d / "cube.stl").string() + " --out " + (d / "x").string(), &out), 2);
  EXPECT_NE(out.find("scale must be given explicitly"), std::string::npos) << out;
  fs::remove_all(d);
}

TEST_F(Commands, EveryCommandHasHelp) {
  for (const char* c : {"", "list", "make", "import", "info"}) {
    std::string out;
    EXPECT_EQ(test::run(kPong + " objects " + c + " --help", &out), 0) << c << ": " << out;
    EXPECT_NE(out.find("Usage"), std::string::npos) << c;
  }
}

// Usage errors (unknown flag, bad choice, missing value or subcommand) exit 2 like every other bad
// input, with one line that names the flag, not CLI11's own codes (105, 109, ...).
TEST_F(Commands, UsageErrorsExitTwoWithOneLine) {
  const std::pair<const char*, const char*> cases[] = {
      {" objects make sphere", "--out"},
      {" objects list --no-such-flag", "--no-such-flag"},
      {" surface extract x --field bogus", "--field"},
      {" surface extract x --void-radius", "--void-radius"},
      {"", "subcommand"},
  };
  for (const auto& [args, names] : cases) {
    std::string out;
    EXPECT_EQ(test::run(kPong + args, &out), 2) << args << ": " << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << args << ": " << out;
    EXPECT_NE(out.find(names), std::string::npos) << args << ": " << out;
  }
}

}  // namespace
}  // namespace pong::datasets
