// The support constraint of grasp synthesis (ours, synthesis_problem.h SupportOptions): every contact's
// friction cone must reach c_i = n_iz + mu sqrt(1 - n_iz^2) >= margin upward in the world frame. Its
// equivalent form n_iz >= z_min, the rows' values and gradients (finite differences in q), bad
// settings, and a box grasped from above whose steep top-edge contacts the constraint removes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "datasets/object.h"
#include "grasp/synthesis.h"
#include "grasp/synthesis_stage.h"
#include "surface/mesh_sdf_surface.h"
#include "tests/capture/test_meshes.h"
#include "tests/grasp/table_box_scene.h"

namespace pong::grasp {
namespace {

using testing::evaluate_around;
using testing::load_robot;

constexpr int kBoxStarts = 4;
constexpr uint64_t kBoxSeed = 0;

// c(n_z) from its definition, for the checks below.
double c_of(double nz, double mu) { return nz + mu * std::sqrt(1 - nz * nz); }

TEST(Support, NormalBoundIsEquivalentToTheConeBound) {
  for (double mu : {0.3, 0.7, 1.0}) {
    for (double margin : {-0.9, -0.3, 0.0, 0.2, 0.5, 1.0}) {
      SupportOptions s;
      s.margin = margin;
      const double z_min = s.min_normal_z(mu);
      EXPECT_NEAR(c_of(z_min, mu), margin, 1e-12) << "mu " << mu << " margin " << margin;
      for (int k = 0; k <= 2000; ++k) {
        const double nz = -1 + k * 0.001;
        if (std::abs(nz - z_min) < 1e-9) continue;
        EXPECT_EQ(c_of(nz, mu) >= margin, nz >= z_min) << "mu " << mu << " margin " << margin << " n_z " << nz;
      }
    }
  }
  // margin 0, mu 0.7: the cone loses its last upward ray 35 deg below horizontal.
  EXPECT_NEAR(SupportOptions{}.min_normal_z(0.7), -std::sin(std::atan(0.7)), 1e-12);
  EXPECT_NEAR(support_value(Eigen::Vector3d(0, 0, -1), 0.7), -1.0, 1e-12);
  EXPECT_NEAR(support_value(Eigen::Vector3d(1, 0, 0), 0.7), 0.7, 1e-12);
}

TEST(Support, BadMarginIsRefusedWithItsName) {
  for (double bad : {-1.0, 1.5, std::nan("")}) {
    SupportOptions s;
    s.margin = bad;
    try {
      s.check();
      ADD_FAILURE() << "margin " << bad << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("support.margin"), std::string::npos) << e.what();
    }
  }
  // The problem refuses it too (ProblemOptions::check), before any evaluation.
  const RobotModel hand = load_robot(RobotMode::FreeHand);
  const surface::SphereSurface ball(Eigen::Vector3d(0, 0, 0.04), 0.04);
  CollisionWorld world(hand);
  world.set_object({capture::testing::icosphere(Eigen::Vector3d(0, 0, 0.04), 0.0405, 2)}, Eigen::Isometry3d::Identity());
  ProblemOptions po;
  po.support.enabled = true;
  po.support.margin = 2.0;
  EXPECT_THROW(GraspProblem(hand, ball, world, Eigen::Isometry3d::Identity(), po), InputError);
}

TEST(Support, StageConfigNamesTheBadField) {
  auto message = [](const Json& cfg) {
    try {
      check_grasp_config(cfg);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message(Json{{"support", {{"enabled", true}, {"margin", 0.2}}}}), "no error");
  EXPECT_EQ(message(Json{{"support", {{"enabled", false}}}}), "no error");
  const std::string range = message(Json{{"support", {{"enabled", true}, {"margin", 1.5}}}});
  EXPECT_NE(range.find("margin"), std::string::npos) << range;
  const std::string typo = message(Json{{"support", {{"enabled", true}, {"margni", 0.2}}}});
  EXPECT_NE(typo.find("margni"), std::string::npos) << typo;
  const std::string type = message(Json{{"support", true}});
  EXPECT_NE(type.find("support"), std::string::npos) << type;
  const std::string flag = message(Json{{"support", {{"enabled", "yes"}}}});
  EXPECT_NE(flag.find("enabled"), std::string::npos) << flag;
}

// The rows' values are z_min - n_iz of the world-frame normals, and their q-gradients (through the
// fingertip Jacobian and the surface Hessian) match central differences. The object frame is tilted
// and turned, so the world z differs from the object's.
TEST(Support, RowsAndGradientsMatchFiniteDifferences) {
  const surface::SphereSurface ball(Eigen::Vector3d(0.005, -0.003, 0.04), 0.04);
  const TriangleMesh mesh = capture::testing::icosphere(Eigen::Vector3d(0.005, -0.003, 0.04), 0.0405, 3);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.5, 0.0, 0.0);
  T.linear() = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  RobotModel hand = load_robot(RobotMode::FreeHand);
  hand.set_nominal_palm_pose(Eigen::Isometry3d(Eigen::Translation3d(T.translation())));
  CollisionWorld world(hand);
  world.set_object({mesh}, T);
  world.set_default_table();
  ProblemOptions po;
  po.support.enabled = true;
  po.support.margin = 0.25;
  GraspProblem problem(hand, ball, world, T, po);
  ASSERT_EQ(problem.num_inequalities() - problem.support_begin(), hand.num_fingertips());
  Kinematics kin(hand);
  Rng rng(11);
  const InitialGuess guess = sample_initial_guess(hand, kin, ball, object_box(mesh), T, {}, rng);
  ASSERT_TRUE(guess.ok) << guess.reason;
  const Eigen::VectorXd q = guess.q;
  const Evaluation e = problem.evaluate(q, true);
  const double z_min = po.support.min_normal_z(po.pyramid.mu);
  const int sb = problem.support_begin();
  double spread = 0;
  for (int i = 0; i < hand.num_fingertips(); ++i) {
    // Recomputed from the contact point: the sphere's inward normal at x, in the world frame.
    const Eigen::Vector3d n_world = T.linear() * (Eigen::Vector3d(0.005, -0.003, 0.04) - e.contacts[i].point).normalized();
    EXPECT_NEAR(e.inequality[sb + i], z_min - n_world.z(), 1e-9) << "row of fingertip " << i;
    EXPECT_NEAR(e.support[i], c_of(n_world.z(), po.pyramid.mu), 1e-9) << "c of fingertip " << i;
    EXPECT_EQ(e.inequality_names[sb + i].rfind("support:", 0), 0u) << e.inequality_names[sb + i];
    spread = std::max(spread, e.inequality_jacobian.row(sb + i).cwiseAbs().maxCoeff());
  }
  ASSERT_GT(spread, 0.1) << "the rows do not depend on q: nothing is tested";
  const double h = 1e-6;
  for (int j = 0; j < problem.dof(); ++j) {
    const auto [em, ep] = evaluate_around(problem, q, j, h);
    for (int i = sb; i < e.inequality.size(); ++i) {
      const double fd = (ep.inequality[i] - em.inequality[i]) / (2 * h);
      EXPECT_NEAR(e.inequality_jacobian(i, j), fd, 1e-6 * std::max(1.0, std::abs(fd)))
          << e.inequality_names[i] << " d/dq_" << j;
    }
  }
  // Off: no rows, but c_i is still reported.
  GraspProblem off(hand, ball, world, T, ProblemOptions{});
  EXPECT_EQ(off.support_begin(), off.num_inequalities());
  EXPECT_EQ(off.num_inequalities(), problem.num_inequalities() - hand.num_fingertips());
  const Evaluation eo = off.evaluate(q, false);
  for (int i = 0; i < hand.num_fingertips(); ++i) EXPECT_NEAR(eo.support[i], e.support[i], 1e-12);
}

// A camera-sized box (11 x 7 x 6.5 cm) on the table, lower than 10 cm, so the starts come from above
// (initial_guess.h): without the constraint, synthesis puts contacts on its top edges whose cones
// cannot lift (c_i < 0, the heavy boxes' failure in simulation); with it, the same starts give grasps
// whose every contact has c_i >= margin, recomputed here from the contact normals, and the
// independent check of a support-enabled problem rejects the unconstrained grasps' steep contacts.
TEST(Support, BoxGraspedFromAboveLosesItsSteepContacts) {
  const testing::TableBoxScene scene(Eigen::Vector3d(-0.055, -0.035, 0), Eigen::Vector3d(0.055, 0.035, 0.065));
  const TriangleMesh& box = scene.mesh;
  const surface::MeshSdfSurface& surface = scene.surface;
  const Eigen::Isometry3d& T = scene.T;
  const RobotModel& robot = scene.robot;
  const CollisionWorld& world = scene.world;
  SynthesisOptions so;
  so.grasps = kBoxStarts;
  so.seed = kBoxSeed;
  so.quiet = true;
  ProblemOptions off_options, on_options;
  on_options.support.enabled = true;
  on_options.support.margin = 0.2;
  const double mu = on_options.pyramid.mu;
  auto min_c = [&](const GraspCandidate& g) {
    double m = 1e9;
    for (const FingertipContact& c : g.evaluation.contacts) m = std::min(m, c_of((T.linear() * c.normal).z(), mu));
    return m;
  };

  GraspProblem off(robot, surface, world, T, off_options);
  const SynthesisResult r_off = synthesize(off, surface, object_box(box), so);
  GraspProblem on(robot, surface, world, T, on_options);
  const SynthesisResult r_on = synthesize(on, surface, object_box(box), so);
  int steep_off = 0, feasible_on = 0;
  for (const GraspCandidate& g : r_off.grasps) {
    if (!g.feasible) continue;
    std::fprintf(stderr, "off: start %d L_fc %.4f min c %.3f\n", g.index, g.evaluation.L_fc, min_c(g));
    if (min_c(g) < 0) {
      ++steep_off;
      // The same grasp fails the support-enabled problem's independent check, naming the class.
      const ConstraintCheck c = check_constraints(on, g.q, so.solver);
      EXPECT_FALSE(c.feasible);
      EXPECT_NE(std::find(c.kinds.begin(), c.kinds.end(), "support"), c.kinds.end());
      EXPECT_LT(c.min_support, 0.0);
    }
  }
  ASSERT_GE(steep_off, 1) << "no top-edge contact without the constraint: the case tests nothing";
  for (const GraspCandidate& g : r_on.grasps) {
    if (!g.feasible) continue;
    ++feasible_on;
    std::fprintf(stderr, "on: start %d L_fc %.4f min c %.3f\n", g.index, g.evaluation.L_fc, min_c(g));
    EXPECT_GE(min_c(g), on_options.support.margin - 2 * so.solver.support_tol) << "start " << g.index;
    EXPECT_GT(g.evaluation.L_fc, 0.0);
    GraspProblem fresh(robot, surface, world, T, on_options);
    EXPECT_TRUE(check_constraints(fresh, g.q, so.solver).feasible) << "start " << g.index;
  }
  EXPECT_GE(feasible_on, kBoxStarts - 1);
}

// The grasp stage's default (kDefaultSupportMargin: on at 0.45, Session 7) and the switch that turns it off,
// as recorded in grasps.json; "enabled" alone takes the default margin.
TEST(Support, StageDefaultIsOnAtItsMarginAndCanBeSwitchedOff) {
  namespace fs = std::filesystem;
  const fs::path base = fs::temp_directory_path() / ("pong_support_default_" + std::to_string(::getpid()));
  const fs::path object_dir = base.string() + "_object";
  datasets::BuiltinOptions bo;
  bo.resolution = 32;
  datasets::save_object(datasets::make_builtin_object("sphere", bo), object_dir);
  auto recorded = [&](const Json& extra, const std::string& name) {
    Json cfg{{"grasps", 1}, {"mode", "free_hand"}, {"quiet", true}, {"preview", false}, {"max_evaluations", 60},
             {"pieces", 1}};
    for (const auto& [k, v] : extra.items()) cfg[k] = v;
    const fs::path out = base / name;
    run_grasp_stage(object_dir.string(), out, cfg);
    const JsonReader s = JsonReader::from_file(out / "grasps.json").at("options").at("support");
    return std::make_pair(s.at("enabled").boolean(), s.at("margin").number());
  };
  EXPECT_EQ(recorded(Json::object(), "default"), std::make_pair(true, kDefaultSupportMargin));
  EXPECT_EQ(recorded(Json{{"support", {{"enabled", true}}}}, "enabled"), std::make_pair(true, kDefaultSupportMargin));
  EXPECT_FALSE(recorded(Json{{"support", {{"enabled", false}}}}, "off").first);
  fs::remove_all(base);
  fs::remove_all(object_dir);
}

// The stage records the setting and each contact's c_i in grasps.json.
TEST(Support, StageRecordsTheSettingAndEachContactsReach) {
  namespace fs = std::filesystem;
  const fs::path out = fs::temp_directory_path() / ("pong_support_test_" + std::to_string(::getpid()));
  const fs::path object_dir = out.string() + "_object";
  fs::remove_all(out);
  datasets::BuiltinOptions bo;
  bo.resolution = 32;
  datasets::save_object(datasets::make_builtin_object("sphere", bo), object_dir);
  run_grasp_stage(object_dir.string(), out,
                  Json{{"grasps", 1}, {"mode", "free_hand"}, {"quiet", true}, {"preview", false},
                       {"support", {{"enabled", true}, {"margin", 0.3}}}});
  const JsonReader doc = JsonReader::from_file(out / "grasps.json");
  const JsonReader s = doc.at("options").at("support");
  EXPECT_TRUE(s.at("enabled").boolean());
  EXPECT_DOUBLE_EQ(s.at("margin").number(), 0.3);
  const auto grasps = doc.at("grasps").items();
  ASSERT_EQ(grasps.size(), 1u);
  if (grasps[0].at("feasible").boolean()) {
    for (const JsonReader& c : grasps[0].at("contacts").items()) EXPECT_GE(c.at("support").number(), 0.3 - 2e-3);
  }
  fs::remove_all(out);
  fs::remove_all(object_dir);
}

}  // namespace
}  // namespace pong::grasp
