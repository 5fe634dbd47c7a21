// The run report in a real browser: a tiny run's report.html is screenshotted by headless Debian
// chromium and the picture must hold the report's images (many distinct colours), not a blank page.
#include "tools/report.h"
#include "tools/driver.h"

#include <gtest/gtest.h>

#include <set>

#include "capture/image.h"
#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/core/json_io.h"
#include "tools_fixtures.h"

namespace pong::tools {
namespace {

using pong::testing::run_pong;
using pong::testing::temp_dir;

int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

int distinct_colours(const capture::ImageU8& img) {
  std::set<uint32_t> colours;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      colours.insert(uint32_t(img.at(x, y, 0)) << 16 | uint32_t(img.at(x, y, 1)) << 8 | img.at(x, y, 2));
  return int(colours.size());
}

// ctest runs every test in its own process, so the checks that need a run share one test (one tiny
// pipeline run, a few seconds) and are split into functions.
void check_self_contained(const fs::path& run);
void check_fill_ins(const fs::path& dir);
void check_chromium(const fs::path& dir);

TEST(Report, OfATinyRunIsSelfContainedFillsInLaterStagesAndRendersInChromium) {
  const fs::path dir = temp_dir("report");
  const auto r = pong::testing::tiny_run(dir / "run");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  {
    SCOPED_TRACE("self-contained");
    check_self_contained(dir / "run");
  }
  {
    SCOPED_TRACE("grasp and execute outputs");
    check_fill_ins(dir);
  }
  {
    SCOPED_TRACE("chromium");
    check_chromium(dir);
  }
  fs::remove_all(dir);
}

void check_self_contained(const fs::path& run) {
  const auto r = run_pong("report " + run.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string html = read_file(run / "report.html");
  // Offline: no external URL of any kind, no script.
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  // contact sheet, held-out pairs (2 views), orbit, sigma mesh, pieces
  EXPECT_GE(count(html, "src=\"data:image/png;base64,"), 6);
  for (const char* s : {"Run summary", "reconstruct", "heldout_psnr_db", "Held-out mean PSNR", "coloured by &sigma;",
                        "Convex pieces"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  // Later stages: a placeholder until their outputs exist (the grasp stage runs in builds that have it).
  EXPECT_EQ(html.find("The grasp stage has not run") != std::string::npos, !fs::exists(run / "grasp" / "grasps.json"));
  EXPECT_EQ(html.find("The execute stage has not run") != std::string::npos, !fs::is_directory(run / "execute"));
  if (stage_available("grasp")) {
    EXPECT_TRUE(fs::exists(run / "grasp" / "grasps.json"));
  }
}

void check_fill_ins(const fs::path& dir) {
  const fs::path run = dir / "run_later";
  fs::remove_all(run);
  fs::copy(dir / "run", run, fs::copy_options::recursive);
  write_json_atomic(run / "grasp" / "grasps.json",
                    Json{{"objective", "pong"},
                         {"grasps", {{{"rank", 0}, {"L_fc", 0.41}, {"solver_status", "converged"}},
                                     {{"rank", 1}, {"L_fc", 0.27}, {"solver_status", "converged"}}}}});
  std::string csv = "# pong pick trajectory\n# units: t in s; joint positions in rad\nt,fr3_joint1,fr3_joint2\n";  // as exported
  for (int i = 0; i <= 50; ++i) csv += std::to_string(0.02 * i) + "," + std::to_string(std::sin(0.1 * i)) + "," + std::to_string(0.01 * i) + "\n";
  write_file_atomic(run / "execute" / "trajectory.csv", csv);
  write_json_atomic(run / "execute" / "sim.json", Json{{"success", true}, {"lift_height_m", 0.1}});
  ASSERT_EQ(run_pong("report " + run.string()).exit_code, 0);
  const std::string html = read_file(run / "report.html");
  EXPECT_EQ(html.find("The grasp stage has not run"), std::string::npos);
  EXPECT_EQ(html.find("The execute stage has not run"), std::string::npos);
  for (const char* s : {"L_fc", "0.41", "converged", "Trajectory", "trajectory plot", "lift_height_m"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  EXPECT_EQ(html.find("too few rows"), std::string::npos);
  // The summary lists the stages in pipeline order.
  EXPECT_LT(html.find("<td>capture</td>"), html.find("<td>reconstruct</td>"));
  EXPECT_LT(html.find("<td>reconstruct</td>"), html.find("<td>surface</td>"));
}

TEST(ReportInput, RefusesAFolderWithoutRunJson) {
  const fs::path d = temp_dir("report_empty");
  fs::create_directories(d);
  EXPECT_THROW(write_report(d), InputError);
  const auto r = run_pong("report " + d.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("run.json: missing"), std::string::npos) << r.output;
  fs::remove_all(d);
}

void check_chromium(const fs::path& dir) {
  const fs::path run = dir / "run";
  const fs::path shot = dir / "shot.png";
  const std::string chromium = fs::exists("/usr/bin/chromium") ? "/usr/bin/chromium" : "chromium";
  // A private profile folder, so concurrent runs and a user's own profile do not interfere.
  const std::string cmd = chromium + " --headless --no-sandbox --disable-gpu --hide-scrollbars --user-data-dir=" +
                          (dir / "profile").string() + " --screenshot=" + shot.string() +
                          " --window-size=1280,2000 file://" + fs::absolute(run / "report.html").string() + " >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd << "\n(chromium is installed by tools/setup.sh)";
  ASSERT_TRUE(fs::exists(shot));
  const capture::ImageU8 img = capture::read_image(shot, 3);
  EXPECT_EQ(img.width, 1280);
  EXPECT_EQ(img.height, 2000);
  // Text and flat tables give a few hundred colours; the embedded renders give thousands.
  EXPECT_GT(distinct_colours(img), 2000);
}

}  // namespace
}  // namespace pong::tools
