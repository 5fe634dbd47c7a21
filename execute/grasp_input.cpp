#include "execute/grasp_input.h"

#include <algorithm>
#include <cmath>

#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/core/json_io.h"
#include "datasets/mesh_io.h"

namespace pong::execute {
namespace {

fs::path resolve_path(const fs::path& file, const std::string& p) {
  fs::path path(p);
  if (path.is_relative()) {
    const fs::path beside = file.parent_path() / path;
    if (fs::exists(beside)) return beside;
  }
  return path;
}

Eigen::Isometry3d rigid_from(const JsonReader& r) {
  const Eigen::MatrixXd m = r.matrix(4, 4);
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0 ||
      (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
    r.fail("not a rigid transform (rotation not orthonormal with det 1, or last row not 0 0 0 1)");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = m.block<3, 1>(0, 3);
  return T;
}

Eigen::Vector3d vec3(const JsonReader& r) { return r.vector(3); }

GraspRecord read_grasp(const JsonReader& g, int dof) {
  GraspRecord rec;
  rec.rank = static_cast<int>(g.at("rank").integer());
  if (auto f = g.find("feasible")) rec.feasible = f->boolean();
  const JsonReader qr = g.at("q");
  const auto items = qr.items();
  // A start for which no initial guess was found has no configuration: nothing to execute.
  if (items.empty() && !rec.feasible) return rec;
  if (static_cast<int>(items.size()) != dof)
    qr.fail("has " + std::to_string(items.size()) + " values, the robot mode needs " + std::to_string(dof));
  rec.q.resize(dof);
  for (int i = 0; i < dof; ++i) {
    if (!items[i].raw().is_number()) items[i].fail("not a number");
    const double v = items[i].raw().get<double>();
    if (!std::isfinite(v)) items[i].fail("not a finite number");
    rec.q[i] = v;
  }
  if (auto l = g.find("L_fc"); l && l->raw().is_number()) rec.L_fc = l->raw().get<double>();
  if (auto s = g.find("seed")) {  // a number, or a decimal string (64-bit seeds do not survive JSON doubles)
    if (s->raw().is_number_unsigned()) {
      rec.seed = s->raw().get<uint64_t>();
    } else if (s->raw().is_string()) {
      try {
        rec.seed = std::stoull(s->string());
      } catch (const std::exception&) {
        s->fail("not a non-negative integer");
      }
    }
  }
  const JsonReader cs = g.at("contacts");
  for (const JsonReader& c : cs.items()) {
    GraspContact gc;
    gc.finger = c.string_or("finger", "");
    gc.point_object = vec3(c.at("point_m"));
    gc.normal_inward = vec3(c.at("normal"));
    if (std::abs(gc.normal_inward.norm() - 1.0) > 1e-3) c.at("normal").fail("not unit length");
    gc.normal_inward.normalize();
    rec.contacts.push_back(gc);
  }
  if (auto t = g.find("fingertip_centres_world_m"); t && t->raw().is_array())
    for (const JsonReader& c : t->items()) rec.tip_centres_world.push_back(vec3(c));
  return rec;
}

}  // namespace

GraspsFile read_grasps_file(const fs::path& path, const RobotFiles& robot_files) {
  const JsonReader r = JsonReader::from_file(path);
  GraspsFile f;
  f.path = path;
  if (r.string_or("format", "") != "pong.grasps") r.at("format").fail("expected \"pong.grasps\"");
  if (r.at("version").integer() != 1) r.at("version").fail("unsupported version (this build reads 1)");
  const JsonReader robot = r.at("robot");
  f.urdf = robot_files.urdf.empty() ? resolve_path(path, robot.at("urdf").string()) : robot_files.urdf;
  f.config = robot_files.config.empty() ? resolve_path(path, robot.at("config").string()) : robot_files.config;
  const std::string mode = robot.at("mode").string();
  if (mode == "arm_hand")
    f.mode = grasp::RobotMode::ArmHand;
  else if (mode == "free_hand")
    f.mode = grasp::RobotMode::FreeHand;
  else
    robot.at("mode").fail("expected \"arm_hand\" or \"free_hand\", got \"" + mode + "\"");
  for (const JsonReader& n : robot.at("joint_names").items()) f.joint_names.push_back(n.string());
  if (auto np = robot.find("nominal_palm_pose"); np && !np->raw().is_null()) f.nominal_palm_pose = rigid_from(*np);
  const JsonReader obj = r.at("object");
  f.object_source = obj.string_or("source", "");
  f.T_world_object = rigid_from(obj.at("T_world_object"));
  if (auto h = obj.find("hulls"); h && h->raw().is_string()) f.hulls = resolve_path(path, h->string());
  f.objective = r.string_or("objective", "");
  const int dof = static_cast<int>(f.joint_names.size()) + (f.mode == grasp::RobotMode::FreeHand ? 6 : 0);
  for (const JsonReader& g : r.at("grasps").items()) f.grasps.push_back(read_grasp(g, dof));
  if (f.grasps.empty()) r.at("grasps").fail("no grasps");
  return f;
}

grasp::RobotModel load_grasp_robot(const GraspsFile& file) {
  // The hint names the flag: a missing recorded path is most often a run folder copied from elsewhere.
  require_file(file.urdf, "robot URDF of " + file.path.string() + " (robot.urdf; re-point with --robot-urdf)");
  require_file(file.config, "robot config of " + file.path.string() + " (robot.config; re-point with --robot-config)");
  grasp::RobotModel model =
      grasp::RobotModel::load(file.urdf, grasp::RobotConfig::from_file(file.config), file.mode);
  const auto& names = model.joint_names();
  const std::string where = file.path.string() + ": robot.joint_names";
  if (names.size() != file.joint_names.size())
    throw InputError(where + ": " + std::to_string(file.joint_names.size()) + " joints but " + file.urdf.string() +
                     " has " + std::to_string(names.size()) + " in this mode (a grasp file from another robot?)");
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] != file.joint_names[i])
      throw InputError(where + "[" + std::to_string(i) + "]: '" + file.joint_names[i] + "' but " +
                       file.urdf.string() + " has '" + names[i] + "' (a grasp file from another robot?)");
  if (file.nominal_palm_pose) model.set_nominal_palm_pose(*file.nominal_palm_pose);
  for (const GraspRecord& g : file.grasps)
    if (static_cast<int>(g.contacts.size()) != model.num_fingertips())
      throw InputError(file.path.string() + ": grasps[rank " + std::to_string(g.rank) + "].contacts: " +
                       std::to_string(g.contacts.size()) + " contacts, the robot has " +
                       std::to_string(model.num_fingertips()) + " fingertips");
  return model;
}

const GraspRecord& grasp_by_rank(const GraspsFile& file, int rank) {
  std::string ranks;
  for (const GraspRecord& g : file.grasps) {
    if (g.rank == rank) return g;
    ranks += (ranks.empty() ? "" : ", ") + std::to_string(g.rank);
  }
  throw InputError(file.path.string() + ": grasps: no grasp of rank " + std::to_string(rank) + " (ranks: " + ranks + ")");
}

std::vector<TriangleMesh> load_convex_pieces(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw IoError(dir.string() + ": convex pieces folder not found");
  std::vector<fs::path> files;
  const fs::path summary = dir / "decomposition.json";
  if (fs::exists(summary)) {
    const JsonReader r = JsonReader::from_file(summary);
    for (const JsonReader& h : r.at("hulls").items()) files.push_back(dir / (h.has("obj") ? h.at("obj") : h.at("stl")).string());
  } else {
    for (const char* ext : {".obj", ".stl"}) {
      for (const auto& e : fs::directory_iterator(dir))
        if (e.is_regular_file() && e.path().extension() == ext) files.push_back(e.path());
      if (!files.empty()) break;
    }
    std::sort(files.begin(), files.end());
  }
  if (files.empty()) throw InputError(dir.string() + ": no convex pieces (decomposition.json, *.obj or *.stl)");
  std::vector<TriangleMesh> pieces;
  for (const fs::path& p : files) {
    TriangleMesh m = datasets::read_mesh(p);
    if (m.num_vertices() < 4) throw InputError(p.string() + ": a convex piece needs at least 4 vertices");
    if (!m.vertices.allFinite()) throw InputError(p.string() + ": non-finite vertex");
    pieces.push_back(std::move(m));
  }
  return pieces;
}

}  // namespace pong::execute
