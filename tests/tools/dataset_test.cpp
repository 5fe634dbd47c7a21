#include "datasets/generator/dataset.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "run_binary.h"

namespace pong::datasets {
namespace {

using pong::testing::run_pong;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pong_dataset_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

constexpr const char* kSmall = R"({
  "format": "pong-dataset", "version": 1, "name": "small", "seed": 5,
  "objects": [{"name": "ball", "source": "sphere", "resolution": 40}, {"name": "brick", "source": "box", "resolution": 40}],
  "captures": [{"name": "tiny", "views": 4, "size": [32, 24], "elevations_deg": [30]},
               {"name": "noisy", "views": 4, "size": [32, 24], "elevations_deg": [30], "image_noise": 2}]
})";

TEST(Dataset, ItemSeedsDependOnNamesNotOrder) {
  EXPECT_EQ(item_seed(5, "ball", "tiny"), item_seed(5, "ball", "tiny"));
  EXPECT_NE(item_seed(5, "ball", "tiny"), item_seed(5, "tiny", "ball"));
  EXPECT_NE(item_seed(5, "ball", "tiny"), item_seed(6, "ball", "tiny"));
}

TEST(Dataset, GeneratesResumesAndIsDeterministic) {
  const fs::path d = temp_dir("gen");
  write_file_atomic(d / "m.json", kSmall);
  const Manifest m = read_manifest(d / "m.json");
  GenerateOptions o;
  o.quiet = true;
  auto records = generate_dataset(m, d / "a", o);
  ASSERT_EQ(records.size(), 4u);
  for (const auto& r : records) EXPECT_EQ(r.status, "done") << r.reason;
  EXPECT_TRUE(fs::exists(d / "a" / "objects" / "ball" / "object.json"));
  EXPECT_TRUE(fs::exists(d / "a" / "captures" / "brick" / "noisy" / "transforms.json"));
  // Re-running skips finished items.
  records = generate_dataset(m, d / "a", o);
  for (const auto& r : records) EXPECT_EQ(r.status, "skipped");
  // Another folder, same manifest: the same bytes.
  generate_dataset(m, d / "b", o);
  EXPECT_EQ(read_file(d / "a/captures/brick/noisy/images/frame_0002.png"),
            read_file(d / "b/captures/brick/noisy/images/frame_0002.png"));
  fs::remove_all(d);
}

TEST(Dataset, AMissingObjectIsRecordedAndTheRestCarryOn) {
  const fs::path d = temp_dir("missing");
  write_file_atomic(d / "m.json", R"({"format": "pong-dataset", "version": 1, "name": "m",
    "objects": [{"name": "ghost", "source": "no/such/folder"}, {"name": "ball", "source": "sphere", "resolution": 32}],
    "captures": [{"name": "tiny", "views": 2, "size": [16, 16], "elevations_deg": [30]}]})");
  const auto r = run_pong("dataset generate -q " + (d / "m.json").string() + " --out " + (d / "out").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("ghost"), std::string::npos) << r.output;
  const auto index = JsonReader::from_file(d / "out" / "dataset.json");
  const auto items = index.at("items").items();
  ASSERT_EQ(items.size(), 2u);
  EXPECT_EQ(items[0].at("status").string(), "failed");
  EXPECT_NE(items[0].at("reason").string().find("no/such/folder"), std::string::npos);
  EXPECT_EQ(items[1].at("status").string(), "done");
  fs::remove_all(d);
}

TEST(Dataset, BadManifestsNameTheField) {
  const fs::path d = temp_dir("bad");
  auto expect_error = [&](const std::string& text, const std::string& fragment) {
    write_file_atomic(d / "m.json", text);
    try {
      read_manifest(d / "m.json");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error(R"({"format": "pong-dataset", "name": "x", "objects": [], "captures": [{"name": "c"}]})", "objects: no objects");
  expect_error(R"({"format": "pong-dataset", "name": "x", "objects": ["sphere", "sphere"], "captures": [{"name": "c"}]})",
               "duplicate object name");
  expect_error(R"({"format": "pong-dataset", "name": "x", "objects": ["sphere"], "captures": [{"name": "c", "views": "many"}]})",
               "captures[0].views: expected an integer");
  expect_error(R"({"format": "other"})", "format");
  expect_error(R"({"format": "pong-dataset", "name": )", "malformed JSON");
  fs::remove_all(d);
}

}  // namespace
}  // namespace pong::datasets
