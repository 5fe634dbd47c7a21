// Bad inputs of the execute stage: grasp files from another robot, missing files, NaN / wrong-length q,
// bad options; each a one-line error naming the file and field.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "execute/execute_stage.h"
#include "execute/grasp_input.h"
#include "execute/simulation.h"
#include "test_grasps.h"

namespace fs = std::filesystem;
using namespace pong::execute;
using pong::Json;

namespace {

struct Fixture {
  fs::path dir;
  test_support::TestGrasp tg;
  Json grasps;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    x.dir = fs::temp_directory_path() / ("pong_execute_input_" + std::to_string(::getpid()));
    fs::remove_all(x.dir);
    x.tg = test_support::make_sphere_grasp(x.dir);
    x.grasps = pong::JsonReader::from_file(x.tg.grasps_json).raw();
    return x;
  }();
  return f;
}

fs::path write_variant(const std::string& name, const Json& j) {
  const fs::path p = fixture().dir / (name + ".json");
  std::ofstream(p) << j.dump(1);
  return p;
}

template <class E>
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << "multi-line error: " << m;
    return m;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no exception";
  return "";
}

}  // namespace

TEST(ExecuteInput, JointNamesFromAnotherRobotAreRefused) {
  Json j = fixture().grasps;
  j["robot"]["joint_names"][3] = "finger_joint_3";
  const fs::path p = write_variant("other_robot", j);
  const std::string m = error_of<pong::InputError>([&] { load_grasp_robot(read_grasps_file(p)); });
  EXPECT_NE(m.find("robot.joint_names[3]"), std::string::npos) << m;
  EXPECT_NE(m.find("another robot"), std::string::npos) << m;
  // A 23-joint list for a free_hand file: the q length no longer matches either.
  j = fixture().grasps;
  j["robot"]["joint_names"].push_back("fr3_joint1");
  const std::string m2 = error_of<pong::InputError>([&] { read_grasps_file(write_variant("extra_joint", j)); });
  EXPECT_NE(m2.find("grasps[0].q"), std::string::npos) << m2;
}

TEST(ExecuteInput, NonFiniteOrShortQIsRefused) {
  Json j = fixture().grasps;
  j["grasps"][0]["q"][9] = nullptr;  // what a NaN becomes in JSON
  std::string m = error_of<pong::InputError>([&] { read_grasps_file(write_variant("nan_q", j)); });
  EXPECT_NE(m.find("grasps[0].q[9]"), std::string::npos) << m;
  j = fixture().grasps;
  j["grasps"][0]["q"].erase(0);
  m = error_of<pong::InputError>([&] { read_grasps_file(write_variant("short_q", j)); });
  EXPECT_NE(m.find("21 values"), std::string::npos) << m;
}

TEST(ExecuteInput, MissingFilesAreIoErrors) {
  const std::string m = error_of<pong::IoError>([&] { read_grasps_file(fixture().dir / "nope.json"); });
  EXPECT_NE(m.find("nope.json"), std::string::npos) << m;
  const std::string m2 = error_of<pong::IoError>([&] { load_convex_pieces(fixture().dir / "no_hulls"); });
  EXPECT_NE(m2.find("no_hulls"), std::string::npos) << m2;
  Json j = fixture().grasps;
  j["robot"]["urdf"] = (fixture().dir / "missing.urdf").string();
  const std::string m3 = error_of<pong::IoError>([&] { load_grasp_robot(read_grasps_file(write_variant("no_urdf", j))); });
  EXPECT_NE(m3.find("missing.urdf"), std::string::npos) << m3;
}

// A run folder copied to another machine: its grasp file names robot files that are not there. The error
// names the grasp file and the flag; RobotFiles re-points them, and the joint-name check still applies.
TEST(ExecuteInput, RecordedRobotFilesCanBeRepointed) {
  const Json& original = fixture().grasps;
  Json j = original;
  j["robot"]["urdf"] = (fixture().dir / "elsewhere" / "fr3_allegro.urdf").string();
  j["robot"]["config"] = (fixture().dir / "elsewhere" / "fr3_allegro.json").string();
  const fs::path p = write_variant("copied_run", j);
  const std::string m = error_of<pong::IoError>([&] { load_grasp_robot(read_grasps_file(p)); });
  EXPECT_NE(m.find("copied_run.json"), std::string::npos) << m;
  EXPECT_NE(m.find("--robot-urdf"), std::string::npos) << m;
  const RobotFiles here{original["robot"]["urdf"].get<std::string>(), original["robot"]["config"].get<std::string>()};
  const GraspsFile f = read_grasps_file(p, here);
  EXPECT_EQ(f.urdf, here.urdf);
  EXPECT_EQ(f.config, here.config);
  EXPECT_EQ(load_grasp_robot(f).joint_names().size(), f.joint_names.size());
  // Only the config given: the URDF stays the recorded (missing) one.
  const std::string m2 = error_of<pong::IoError>([&] { load_grasp_robot(read_grasps_file(p, {{}, here.config})); });
  EXPECT_NE(m2.find("elsewhere"), std::string::npos) << m2;
  // Re-pointed to a robot with other joints: still refused.
  Json other = original;
  other["robot"]["joint_names"][3] = "finger_joint_3";
  const fs::path po = write_variant("copied_other_robot", other);
  const std::string m3 = error_of<pong::InputError>([&] { load_grasp_robot(read_grasps_file(po, here)); });
  EXPECT_NE(m3.find("another robot"), std::string::npos) << m3;
}

TEST(ExecuteInput, BadFormatTransformAndRank) {
  Json j = fixture().grasps;
  j["format"] = "something.else";
  EXPECT_NE(error_of<pong::InputError>([&] { read_grasps_file(write_variant("format", j)); }).find("format"), std::string::npos);
  j = fixture().grasps;
  j["object"]["T_world_object"][0][0] = 2.0;
  EXPECT_NE(error_of<pong::InputError>([&] { read_grasps_file(write_variant("scaled", j)); }).find("T_world_object"),
            std::string::npos);
  const GraspsFile f = read_grasps_file(fixture().tg.grasps_json);
  EXPECT_NE(error_of<pong::InputError>([&] { grasp_by_rank(f, 5); }).find("no grasp of rank 5"), std::string::npos);
}

TEST(ExecuteInput, FingertipCentresThatDisagreeWithFkAreRefused) {
  Json j = fixture().grasps;
  j["grasps"][0]["fingertip_centres_world_m"][2][0] = j["grasps"][0]["fingertip_centres_world_m"][2][0].get<double>() + 0.01;
  const fs::path p = write_variant("tips", j);
  const GraspsFile f = read_grasps_file(p);
  std::unique_ptr<pong::grasp::RobotModel> hand;
  const std::string m = error_of<pong::InputError>(
      [&] { prepare_grasp(f, f.grasps[0], load_convex_pieces(fixture().tg.hulls), 0.1, 0.01, hand); });
  EXPECT_NE(m.find("fingertip_centres_world_m[2]"), std::string::npos) << m;
}

TEST(ExecuteInput, BadOptions) {
  EXPECT_THROW(PickupOptions::from_json(Json{{"lift_duration_s", 0}}), pong::InputError);
  EXPECT_THROW(PickupOptions::from_json(Json{{"perturb_frequency_hz", {1, 2}}}), pong::InputError);
  EXPECT_THROW(PickupOptions::from_json(Json{{"perturb", "yes"}}), pong::InputError);
  const PickupOptions o = PickupOptions::from_json(Json{{"perturb", true}, {"lift_height_m", 0.1}});
  EXPECT_TRUE(o.perturb);
  EXPECT_DOUBLE_EQ(o.lift_height_m, 0.1);
  const std::string m = error_of<pong::InputError>([] { run_execute_stage("/nonexistent_run", Json{{"bogus", 1}}); });
  EXPECT_NE(m.find("execute.bogus"), std::string::npos) << m;
}

// The options a sim.json records ("settings", PickupOptions::to_json) are a valid input and give the same
// options back, the simulation model's unit-suffixed keys included; misspelt keys are refused by name.
TEST(ExecuteInput, RecordedSettingsRoundTripAndUnknownKeysAreRefused) {
  PickupOptions o;
  o.perturb = true;
  o.lift_height_m = 0.15;
  o.model.kp_hand = 4.5;
  o.model.friction = 0.9;
  o.model.torsional_friction = 0.01;
  o.model.solref_dampratio = 0.8;
  o.model.elliptic_cone = false;
  o.model.table_plane = false;
  o.model.kp_arm = {500, 500, 500, 500, 200, 100, 40};
  o.model.kd_arm = {40, 40, 40, 15, 15, 15, 8};
  o.model.extra_damping = 0.002;
  o.model.nconmax = 400;
  const PickupOptions back = PickupOptions::from_json(o.to_json());
  EXPECT_EQ(back.to_json(), o.to_json());
  EXPECT_DOUBLE_EQ(back.model.kp_hand, 4.5);
  EXPECT_DOUBLE_EQ(back.model.torsional_friction, 0.01);
  EXPECT_FALSE(back.model.table_plane);
  EXPECT_FALSE(back.model.elliptic_cone);
  // The short names (--kp writes model.kp_hand) still work.
  EXPECT_DOUBLE_EQ(PickupOptions::from_json(Json{{"model", {{"kp_hand", 6.0}, {"friction", 1.0}}}}).model.kp_hand, 6.0);
  std::string m = error_of<pong::InputError>([] { PickupOptions::from_json(Json{{"lift_hieght_m", 0.1}}); });
  EXPECT_NE(m.find("lift_hieght_m: unknown field"), std::string::npos) << m;
  m = error_of<pong::InputError>([] { PickupOptions::from_json(Json{{"model", {{"kp_hnd", 3.0}}}}); });
  EXPECT_NE(m.find("model.kp_hnd: unknown field"), std::string::npos) << m;
  m = error_of<pong::InputError>([] { PickupOptions::from_json(Json{{"model", {{"friction", {0.7, 0.1, 0.1, 0.1}}}}}); });
  EXPECT_NE(m.find("model.friction"), std::string::npos) << m;
  m = error_of<pong::InputError>([] { PickupOptions::from_json(Json{{"model", {{"cone", "round"}}}}); });
  EXPECT_NE(m.find("model.cone"), std::string::npos) << m;
  EXPECT_THROW(PickupOptions::from_json(Json{{"model", {{"nconmax", 0}}}}), pong::InputError);
}

TEST(ExecuteInput, FreeHandNominalPalmPoseOfTheGraspStageIsRecognised) {
  // The grasp stage sets the FreeHand nominal palm pose to the object position without writing it: the palm
  // coordinates t are then relative to that position. The fingertip centres tell which convention holds.
  const GraspsFile f0 = read_grasps_file(fixture().tg.grasps_json);
  std::unique_ptr<pong::grasp::RobotModel> h0, h1;
  const PreparedGrasp p0 = prepare_grasp(f0, f0.grasps[0], load_convex_pieces(fixture().tg.hulls), 0.1, 0.01, h0);
  Json j = fixture().grasps;
  const Eigen::Vector3d p(0.3, -0.1, 0.02);
  for (int k = 0; k < 3; ++k) {
    j["object"]["T_world_object"][k][3] = j["object"]["T_world_object"][k][3].get<double>() + p[k];
    j["grasps"][0]["q"][k] = j["grasps"][0]["q"][k].get<double>() - p[k];
  }
  const GraspsFile f1 = read_grasps_file(write_variant("nominal", j));
  const PreparedGrasp p1 = prepare_grasp(f1, f1.grasps[0], load_convex_pieces(fixture().tg.hulls), 0.1, 0.01, h1);
  EXPECT_LT((p1.scene.palm_world.matrix() - p0.scene.palm_world.matrix()).norm(), 1e-9);
}
