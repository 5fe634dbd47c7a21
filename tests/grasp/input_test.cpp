// Bad input gives a clear InputError naming the field (never a crash or a silent NaN), and the
// `pong grasp eval` command end to end through the binary.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "grasp/ferrari_canny.h"
#include "grasp/gaussian_polygon.h"
#include "grasp/grasp_json.h"
#include "grasp/min_weight.h"
#include "grasp/monte_carlo.h"
#include "grasp/pong_bound.h"
#include "grasp_test_util.h"

namespace pong::grasp {
namespace {

namespace fs = std::filesystem;
using testing::case_c;

std::string input_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("WRONG EXCEPTION: ") + e.what();
  }
  return "NO ERROR";
}

#define EXPECT_INPUT_ERROR(expr, needle)                                 \
  do {                                                                   \
    const std::string m_ = input_error([&] { (void)(expr); });          \
    EXPECT_NE(m_.find(needle), std::string::npos) << "message: " << m_; \
  } while (0)

const Eigen::Matrix2Xd kSig = Eigen::Matrix2Xd::Constant(2, 4, 0.2);

TEST(BadInput, OptionsNameTheField) {
  PyramidOptions p;
  p.mu = 0.0;
  EXPECT_INPUT_ERROR(min_weight(case_c(), p), "mu:");
  p.mu = -0.5;
  EXPECT_INPUT_ERROR(pong_bound(case_c(), kSig, p), "mu:");
  p.mu = std::numeric_limits<double>::quiet_NaN();
  EXPECT_INPUT_ERROR(ferrari_canny_l1(case_c(), p), "mu:");
  p = PyramidOptions{};
  p.n_s = 2;
  EXPECT_INPUT_ERROR(min_weight(case_c(), p), "n_s:");
  p = PyramidOptions{};
  p.torque_scale = 0.0;
  EXPECT_INPUT_ERROR(min_weight(case_c(), p), "torque_scale:");
  PongOptions o;
  o.K = 2;
  EXPECT_INPUT_ERROR(pong_bound(case_c(), kSig, {}, o), "K:");
  o = PongOptions{};
  o.nodes = 1;
  EXPECT_INPUT_ERROR(pong_bound(case_c(), kSig, {}, o), "nodes:");
  o.nodes = 65;
  EXPECT_INPUT_ERROR(pong_bound(case_c(), kSig, {}, o), "nodes:");
  EXPECT_INPUT_ERROR(gauss_legendre(0), "nodes:");
  MonteCarloOptions mo;
  mo.samples = 0;
  std::mt19937_64 rng(1);
  EXPECT_INPUT_ERROR(monte_carlo_pfc(case_c(), kSig, {}, mo, rng), "samples:");
}

TEST(BadInput, SigmasNameTheEntry) {
  Eigen::Matrix2Xd s = kSig;
  s(1, 2) = 0.0;
  EXPECT_INPUT_ERROR(pong_bound(case_c(), s), "sigmas[2][1]: must be > 0");
  s(1, 2) = -0.1;
  EXPECT_INPUT_ERROR(pong_bound(case_c(), s), "sigmas[2][1]");
  s(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_INPUT_ERROR(pong_bound(case_c(), s), "sigmas[2][1]: not a finite number");
  EXPECT_INPUT_ERROR(pong_bound(case_c(), Eigen::Matrix2Xd::Constant(2, 3, 0.1)), "sigmas: expected 4");
  std::mt19937_64 rng(1);
  EXPECT_INPUT_ERROR(monte_carlo_pfc(case_c(), Eigen::Matrix2Xd::Constant(2, 4, -1.0), {}, {}, rng), "sigmas[0][0]");
}

TEST(BadInput, ContactsNameTheField) {
  ContactSet c = case_c();
  c.normals.col(1) *= 2.0;
  EXPECT_INPUT_ERROR(min_weight(c, {}), "normals[1]: not unit length");
  c = case_c();
  c.normals.col(3).setZero();
  EXPECT_INPUT_ERROR(pong_bound(c, kSig), "normals[3]: zero vector");
  c = case_c();
  c.normals(0, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_INPUT_ERROR(ferrari_canny_l1(c, {}), "normals[2]: not a finite vector");
  c = case_c();
  c.points(1, 0) = std::numeric_limits<double>::infinity();
  EXPECT_INPUT_ERROR(min_weight(c, {}), "contacts[0]: not a finite vector");
  c = case_c();
  c.t1.col(0) = c.normals.col(0);
  EXPECT_INPUT_ERROR(pong_bound(c, kSig), "t1[0]: not orthogonal to the normal");
  c = case_c();
  c.t2.col(1) = c.t1.col(1);
  EXPECT_INPUT_ERROR(pong_bound(c, kSig), "t2[1]: not orthogonal to t1");
  c = case_c();
  c.normals.conservativeResize(3, 3);
  EXPECT_INPUT_ERROR(min_weight(c, {}), "normals: expected 4");
  c = case_c();
  c.t2.conservativeResize(3, 5);
  EXPECT_INPUT_ERROR(min_weight(c, {}), "t2: expected 4");
  Eigen::Matrix3Xd x1(3, 1), n1(3, 1);
  x1 << 0.03, 0, 0;
  n1 << -1, 0, 0;
  EXPECT_INPUT_ERROR(min_weight(make_contacts(x1, n1), {}), "at least 2 contacts");
  EXPECT_INPUT_ERROR(pong_bound(make_contacts(x1, n1), Eigen::Matrix2Xd::Constant(2, 1, 0.1)), "at least 2 contacts");
}

// ---- JSON ----
const char* kCaseCJson = R"({
  "mu": 0.7, "n_s": 4, "K": 8, "nodes": 32,
  "grasps": [
    {"name": "case C", "contacts": [[0.03,0.01,0.005],[-0.03,-0.005,0.01],[0.008,0.03,-0.01],[-0.01,-0.03,0]],
     "normals": [[-1,0,0],[1,0,0],[0,-1,0],[0,1,0]], "sigma": 0.3},
    {"name": "two fingers", "contacts": [[0.03,0,0],[-0.03,0,0]], "normals": [[-1,0,0],[1,0,0]],
     "sigmas": [[0.1,0.1],[0.1,0.2]]}
  ]})";

TEST(GraspJson, ParsesAndEvaluates) {
  const GraspFile f = parse_grasp_json(kCaseCJson, "g.json");
  ASSERT_EQ(f.grasps.size(), 2u);
  EXPECT_EQ(f.pong.nodes, 32);
  const auto m = evaluate_grasps(f, EvalSettings{});
  ASSERT_TRUE(m[0].pong.has_value());
  EXPECT_NEAR(m[0].pong->L, 0.04888816202, 5e-12);
  EXPECT_FALSE(m[1].min_weight.force_closure);
  EXPECT_EQ(m[1].pong->L, 0.0);
  const Json j = metrics_to_json(f, EvalSettings{}, m);
  EXPECT_NEAR(j["grasps"][0]["pong"]["L_fc"].get<double>(), 0.04888816202, 5e-12);
  EXPECT_EQ(j["grasps"][1]["pong"]["status"], "not force closure");
}

TEST(GraspJson, ErrorsNameFileAndField) {
  EXPECT_INPUT_ERROR(parse_grasp_json("{\"contacts\": [[0,0,0]", "bad.json"), "bad.json: malformed JSON");
  EXPECT_INPUT_ERROR(parse_grasp_json(R"({"normals": [[1,0,0],[-1,0,0]]})", "g.json"), "g.json: contacts: missing");
  EXPECT_INPUT_ERROR(parse_grasp_json(R"({"contacts": [[0,0,0],[1,0]], "normals": [[1,0,0],[-1,0,0]]})", "g.json"),
                     "g.json: contacts[1]: expected 3 numbers");
  EXPECT_INPUT_ERROR(
      parse_grasp_json(R"({"grasps": [{"contacts": [[0,0,0],[1,0,0]], "normals": [[1,0,0],[-2,0,0]]}]})", "g.json"),
      "g.json: grasps[0].normals[1]: not unit length");
  EXPECT_INPUT_ERROR(parse_grasp_json(R"({"contacts": [[0,0,0],[1,0,0]], "normals": [[1,0,0]]})", "g.json"),
                     "g.json: normals: expected 2 normals");
  EXPECT_INPUT_ERROR(
      parse_grasp_json(R"({"contacts": [[0,0,0],[1,0,0]], "normals": [[1,0,0],[-1,0,0]], "sigma": -1})", "g.json"),
      "g.json: sigma: must be > 0");
  EXPECT_INPUT_ERROR(parse_grasp_json(
                         R"({"contacts": [[0,0,0],[1,0,0]], "normals": [[1,0,0],[-1,0,0]], "sigmas": [[0.1,0.1]]})",
                         "g.json"),
                     "g.json: sigmas: expected 2 pairs");
  EXPECT_INPUT_ERROR(
      parse_grasp_json(R"({"mu": -1, "contacts": [[0,0,0],[1,0,0]], "normals": [[1,0,0],[-1,0,0]]})", "g.json"),
      "g.json: mu:");
  EXPECT_INPUT_ERROR(
      parse_grasp_json(R"({"nodes": 100, "contacts": [[0,0,0],[1,0,0]], "normals": [[1,0,0],[-1,0,0]]})", "g.json"),
      "g.json: nodes:");
  EXPECT_INPUT_ERROR(parse_grasp_json("[1,2]", "g.json"), "g.json: expected a JSON object");
}

// ---- the binary ----
struct CmdResult {
  int code;
  std::string out, err;
};

CmdResult run(const std::string& args, const fs::path& dir) {
  const fs::path o = dir / "stdout.txt", e = dir / "stderr.txt";
  const std::string cmd = std::string(PONG_BINARY) + " " + args + " > " + o.string() + " 2> " + e.string();
  const int status = std::system(cmd.c_str());
  auto slurp = [](const fs::path& p) {
    std::ifstream f(p);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  };
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(o), slurp(e)};
}

TEST(GraspEvalCommand, EndToEnd) {
  const fs::path dir = fs::temp_directory_path() / ("pong_grasp_eval_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    std::ofstream f(dir / "grasps.json");
    f << kCaseCJson;
  }
  const CmdResult r = run("grasp eval " + (dir / "grasps.json").string() + " --out " + (dir / "m.json").string() +
                        " --gradient --mc-samples 500 --seed 5",
                    dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("case C"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0.048888"), std::string::npos) << r.out;
  const JsonReader m = JsonReader::from_file(dir / "m.json");
  const auto grasps = m.at("grasps").items();
  ASSERT_EQ(grasps.size(), 2u);
  EXPECT_NEAR(grasps[0].at("pong").at("L_fc").number(), 0.04888816202, 5e-12);
  EXPECT_NEAR(grasps[0].at("min_weight").at("l_star").number(), 0.04968992, 5e-9);
  EXPECT_NEAR(grasps[0].at("ferrari_canny_l1").at("epsilon").number(), 0.00709080, 5e-9);
  EXPECT_EQ(grasps[0].at("pong").at("gradient").at("x").items().size(), 4u);
  EXPECT_NEAR(grasps[0].at("pong").at("gradient").at("x").items()[0].items()[2].number(), -0.54976, 5e-6);
  const double p = grasps[0].at("monte_carlo").at("p").number();
  EXPECT_GE(p, grasps[0].at("pong").at("L_fc").number());
  EXPECT_FALSE(grasps[1].at("min_weight").at("force_closure").boolean());

  // Malformed JSON: non-zero exit (InputError: 2), one line on stderr naming the file.
  {
    std::ofstream f(dir / "bad.json");
    f << "{\"grasps\": [ {\"contacts\": [[0, 0, 0], }";
  }
  const CmdResult b = run("grasp eval " + (dir / "bad.json").string() + " --out " + (dir / "m2.json").string(), dir);
  EXPECT_EQ(b.code, 2);
  EXPECT_NE(b.err.find("bad.json: malformed JSON"), std::string::npos) << b.err;
  EXPECT_EQ(std::count(b.err.begin(), b.err.end(), '\n'), 1) << b.err;
  EXPECT_FALSE(fs::exists(dir / "m2.json"));
  // A bad field: exit 2, the field named.
  {
    std::ofstream f(dir / "bad2.json");
    f << R"({"contacts": [[0,0,0],[1,0,0]], "normals": [[1,0,0],[0,0,0]]})";
  }
  const CmdResult c = run("grasp eval " + (dir / "bad2.json").string(), dir);
  EXPECT_EQ(c.code, 2);
  EXPECT_NE(c.err.find("normals[1]: zero vector"), std::string::npos) << c.err;
  // A bad option.
  const CmdResult d = run("grasp eval " + (dir / "grasps.json").string() + " --mu -1", dir);
  EXPECT_EQ(d.code, 2);
  EXPECT_NE(d.err.find("mu"), std::string::npos) << d.err;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace pong::grasp
