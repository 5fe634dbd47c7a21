// RobotModel bad input: each error is one line naming the file and what is wrong.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "datasets/core/error.h"
#include "grasp/robot_model.h"

namespace pong::grasp {
namespace {

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Expects InputError whose one-line message contains `needle`.
void expect_input_error(const std::string& urdf, const std::string& needle, const RobotConfig& c = RobotConfig::defaults(),
                        RobotMode mode = RobotMode::ArmHand) {
  try {
    RobotModel::from_string(urdf, "bad.urdf", c, mode);
    ADD_FAILURE() << "no error, expected: " << needle;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_EQ(msg.rfind("bad.urdf", 0), 0u) << msg;
  }
}

std::string replace_once(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

const std::string& hand_urdf() {
  static const std::string s = read(default_hand_urdf());
  return s;
}

TEST(RobotModelInput, LoadsShippedFiles) {
  EXPECT_NO_THROW(RobotModel::from_string(hand_urdf(), "bad.urdf"));
  EXPECT_THROW(RobotModel::load("no/such/file.urdf"), IoError);
}

TEST(RobotModelInput, MissingFingertipLink) {
  RobotConfig c;
  c.fingertip_links[2] = "link_11.0_tipp";
  expect_input_error(hand_urdf(), "missing fingertip link 'link_11.0_tipp'", c);
}

TEST(RobotModelInput, InvertedJointLimits) {
  const std::string bad = replace_once(hand_urdf(), R"(<limit lower="-0.196" upper="1.61")",
                                       R"(<limit lower="1.61" upper="-0.196")");
  expect_input_error(bad, "joint 'joint_1.0': inverted or empty joint limits");
}

TEST(RobotModelInput, MissingJointLimits) {
  const std::string bad = std::regex_replace(hand_urdf(), std::regex(R"(<limit lower="-0.174"[^>]*/>)"), "");
  EXPECT_THROW(RobotModel::from_string(bad, "bad.urdf"), InputError);  // urdfdom rejects it
}

TEST(RobotModelInput, NonFiniteOrigin) {
  const std::string bad = replace_once(hand_urdf(), R"(xyz="0 0 0.054")", R"(xyz="0 nan 0.054")");
  try {
    RobotModel::from_string(bad, "bad.urdf");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    // urdfdom either rejects "nan" itself or passes it through to our check.
    EXPECT_EQ(std::string(e.what()).rfind("bad.urdf", 0), 0u) << e.what();
  }
}

TEST(RobotModelInput, UnknownLinkInConfig) {
  RobotConfig c;
  c.margins["link_99.0"] = 0.01;
  expect_input_error(read(default_urdf()), "config margins.links: unknown link 'link_99.0'", c);
  RobotConfig d;
  d.hand_root = "hand";
  expect_input_error(hand_urdf(), "config hand_root: link 'hand' not in the URDF", d);
}

TEST(RobotModelInput, FingertipRadiusMismatch) {
  RobotConfig c;
  c.fingertip_radius = 0.01;
  expect_input_error(hand_urdf(), "differs from config fingertips.radius", c);
}

TEST(RobotModelInput, WrongHomeCount) {
  RobotConfig c;
  c.home_hand.resize(15);
  expect_input_error(hand_urdf(), "home_pose_deg.hand: 15 values for 16 joints", c);
}

TEST(RobotModelInput, MalformedXml) { expect_input_error("<robot name='x'><link name=", "not a valid URDF"); }

TEST(RobotModelInput, ConfigFile) {
  const auto dir = std::filesystem::temp_directory_path() / "pong_robot_model_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream(dir / "c.json") << R"({"fingertips": {"radius": -1}})";
  }
  EXPECT_THROW(RobotConfig::from_file(dir / "c.json"), InputError);
  {
    std::ofstream(dir / "c.json") << R"({"excluded_pairs": [["palm_link"]]})";
  }
  EXPECT_THROW(RobotConfig::from_file(dir / "c.json"), InputError);
  const RobotConfig shipped = RobotConfig::from_file(default_robot_config());
  const RobotConfig def = RobotConfig::defaults();
  EXPECT_EQ(shipped.fingertip_links, def.fingertip_links);
  EXPECT_EQ(shipped.margins, def.margins);
  EXPECT_EQ(shipped.excluded_pairs, def.excluded_pairs);
  ASSERT_EQ(shipped.home_hand.size(), def.home_hand.size());
  for (size_t k = 0; k < def.home_hand.size(); ++k) EXPECT_NEAR(shipped.home_hand[k], def.home_hand[k], 1e-15);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pong::grasp
