// RobotModel: urdfdom parse, validation, configuration order, collision shapes, self-collision pairs.
#include "grasp/robot_model.h"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"

namespace pong::grasp {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kFreeTranslation = 2.0;  // m, FreeHand bound per axis on t

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

bool finite3(double x, double y, double z) { return std::isfinite(x) && std::isfinite(y) && std::isfinite(z); }

Eigen::Isometry3d to_isometry(const urdf::Pose& p, const std::string& where) {
  double qx, qy, qz, qw;
  p.rotation.getQuaternion(qx, qy, qz, qw);
  if (!finite3(p.position.x, p.position.y, p.position.z) || !finite3(qx, qy, qz) || !std::isfinite(qw))
    throw InputError(where + ": non-finite origin");
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

// Natural order: digit runs compare by value, so joint_4.0 < joint_12.0 (the Allegro driver order).
bool natural_less(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      const long long va = std::stoll(a.substr(i, i2 - i)), vb = std::stoll(b.substr(j, j2 - j));
      if (va != vb) return va < vb;
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

}  // namespace

const char* shape_type_name(ShapeType type) {
  switch (type) {
    case ShapeType::Box: return "box";
    case ShapeType::Sphere: return "sphere";
    case ShapeType::Cylinder: return "cylinder";
    case ShapeType::Capsule: return "capsule";
  }
  return "?";
}

RobotConfig RobotConfig::defaults() {
  RobotConfig c;
  c.margins = {{"palm_link", 0.01}};
  for (int f = 0; f < 4; ++f) {
    const int b = 4 * f;
    c.margins["link_" + std::to_string(b) + ".0"] = 0.01;          // base
    c.margins["link_" + std::to_string(b + 1) + ".0"] = 0.005;     // proximal
    c.margins["link_" + std::to_string(b + 2) + ".0"] = 0.005;     // medial
    c.margins["link_" + std::to_string(b + 3) + ".0"] = 0.002;     // distal
    c.margins["link_" + std::to_string(b + 3) + ".0_tip"] = 0.0;   // fingertip sphere
  }
  c.excluded_pairs = {{"palm_link", "link_0.0"},   {"palm_link", "link_4.0"},  {"palm_link", "link_8.0"},
                      {"palm_link", "link_12.0"},  {"palm_link", "link_13.0"}, {"palm_link", "connector"},
                      {"palm_link", "camera_link"}, {"palm_link", "fr3_link7"}, {"link_12.0", "connector"},
                      {"link_12.0", "fr3_link7"}};
  c.table_excluded_links = {"fr3_link0", "fr3_link1"};
  const double d = kPi / 180;
  c.home_arm = {0, -45 * d, 0, -135 * d, 0, 90 * d, 45 * d};
  for (double v : {0, -10, 45, 45, 0, -10, 45, 45, 5, -5, 50, 45, 60, 25, 15, 45}) c.home_hand.push_back(v * d);
  c.preshape_hand = {0, 0.5, 0.5, 0.5, 0, 0.5, 0.5, 0.5, 0, 0.5, 0.5, 0.5, 1.2, 0.5, 0.5, 0.4};
  return c;
}

RobotConfig RobotConfig::from_file(const std::filesystem::path& path) {
  RobotConfig c = defaults();
  const JsonReader r = JsonReader::from_file(path);
  auto numbers = [](const JsonReader& a) {
    std::vector<double> v;
    for (const auto& x : a.items()) v.push_back(x.number());
    return v;
  };
  if (auto f = r.find("fingertips")) {
    if (auto l = f->find("links")) {
      c.fingertip_links.clear();
      for (const auto& x : l->items()) c.fingertip_links.push_back(x.string());
    }
    c.fingertip_radius = f->number_or("radius", c.fingertip_radius);
  }
  if (auto m = r.find("margins")) {
    c.default_margin = m->number_or("default", c.default_margin);
    if (auto l = m->find("links")) {
      c.margins.clear();
      for (const auto& k : l->keys()) c.margins[k] = l->at(k).number();
    }
  }
  if (auto e = r.find("excluded_pairs")) {
    c.excluded_pairs.clear();
    for (const auto& p : e->items()) {
      const auto ab = p.items();
      if (ab.size() != 2) p.fail("expected a pair of link names");
      c.excluded_pairs.emplace_back(ab[0].string(), ab[1].string());
    }
  }
  if (auto t = r.find("table_excluded_links")) {
    c.table_excluded_links.clear();
    for (const auto& x : t->items()) c.table_excluded_links.push_back(x.string());
  }
  c.hand_root = r.string_or("hand_root", c.hand_root);
  c.camera_link = r.string_or("camera_link", c.camera_link);
  const double d = kPi / 180;
  if (auto h = r.find("home_pose_deg")) {
    if (auto a = h->find("arm")) {
      c.home_arm = numbers(*a);
      for (double& v : c.home_arm) v *= d;
    }
    if (auto a = h->find("hand")) {
      c.home_hand = numbers(*a);
      for (double& v : c.home_hand) v *= d;
    }
  }
  if (auto p = r.find("preshape"))
    if (auto a = p->find("hand")) c.preshape_hand = numbers(*a);
  for (double m : {c.fingertip_radius, c.default_margin})
    if (!(m >= 0)) r.fail("fingertips.radius / margins.default: must be >= 0");
  for (const auto& [k, m] : c.margins)
    if (!(m >= 0) || !std::isfinite(m)) r.fail("margins.links." + k + ": must be finite and >= 0");
  return c;
}

class RobotModelBuilder {
 public:
  RobotModelBuilder(RobotModel& m, const std::string& file) : m_(m), file_(file) {}

  void build(const urdf::ModelInterface& urdf) {
    const RobotConfig& c = m_.config_;
    auto root = urdf.getRoot();
    if (!root) fail("no root link");
    // Hand subtree membership (for FreeHand and the hand flags).
    auto hand_root = urdf.getLink(c.hand_root);
    if (!hand_root) fail("config hand_root: link '" + c.hand_root + "' not in the URDF");
    std::set<std::string> hand_links;
    std::function<void(const urdf::LinkConstSharedPtr&)> mark = [&](const urdf::LinkConstSharedPtr& l) {
      hand_links.insert(l->name);
      for (const auto& ch : l->child_links) mark(ch);
    };
    mark(hand_root);
    const bool hand_only_urdf = root->name == c.hand_root;
    // Names in the config must exist in the URDF, except arm-side names for a hand-only URDF.
    auto check_name = [&](const std::string& name, const std::string& field) {
      if (urdf.getLink(name)) return true;
      if (hand_only_urdf) return false;
      fail("config " + field + ": unknown link '" + name + "'");
    };
    for (const auto& [k, v] : c.margins) check_name(k, "margins.links");
    for (const auto& [a, b] : c.excluded_pairs) {
      check_name(a, "excluded_pairs");
      check_name(b, "excluded_pairs");
    }
    for (const auto& l : c.table_excluded_links) check_name(l, "table_excluded_links");
    for (const auto& l : c.fingertip_links)
      if (!urdf.getLink(l)) fail("missing fingertip link '" + l + "'");
      else if (!hand_links.count(l)) fail("fingertip link '" + l + "' is not below hand_root '" + c.hand_root + "'");

    auto start = m_.mode_ == RobotMode::FreeHand ? urdf::LinkConstSharedPtr(hand_root) : root;
    std::vector<std::string> hand_joint_names, arm_joint_names;
    add_link(start, -1, nullptr, hand_links);
    // Configuration vectors.
    const int free = m_.free_dof();
    const int n = free + static_cast<int>(m_.joint_names_.size());
    m_.lower_.resize(n);
    m_.upper_.resize(n);
    m_.velocity_.resize(n);
    m_.effort_.resize(n);
    for (int k = 0; k < free; ++k) {
      const double b = k < 3 ? kFreeTranslation : kPi;
      m_.lower_[k] = -b;
      m_.upper_[k] = b;
      m_.velocity_[k] = m_.effort_[k] = std::numeric_limits<double>::infinity();
    }
    for (size_t k = 0; k < limits_.size(); ++k) {
      m_.lower_[free + k] = limits_[k][0];
      m_.upper_[free + k] = limits_[k][1];
      m_.velocity_[free + k] = limits_[k][2];
      m_.effort_[free + k] = limits_[k][3];
    }
    // Fingertips.
    m_.fingertip_radius_ = c.fingertip_radius;
    for (const auto& name : c.fingertip_links) {
      const int li = m_.link_index(name);
      m_.fingertips_.push_back(li);
      int sphere = -1;
      for (int s : m_.links_[li].shapes)
        if (m_.shapes_[s].type == ShapeType::Sphere) sphere = s;
      if (sphere < 0) {  // the URDF has no tip sphere: add one of the configured radius at the tip frame
        CollisionShape s;
        s.type = ShapeType::Sphere;
        s.link = li;
        s.size = Eigen::Vector3d(c.fingertip_radius, 0, 0);
        s.margin = m_.links_[li].margin;
        s.hand = true;
        sphere = static_cast<int>(m_.shapes_.size());
        m_.shapes_.push_back(s);
        m_.links_[li].shapes.push_back(sphere);
      } else if (std::abs(m_.shapes_[sphere].size[0] - c.fingertip_radius) > 1e-9) {
        fail("fingertip link '" + name + "': collision sphere radius " + fmt(m_.shapes_[sphere].size[0]) +
             " differs from config fingertips.radius " + fmt(c.fingertip_radius));
      }
      m_.shapes_[sphere].fingertip = true;
      m_.fingertip_shapes_.push_back(sphere);
    }
    m_.hand_root_ = m_.link_index(c.hand_root);
    m_.camera_link_ = m_.find_link(c.camera_link);
    // Home / preshape: counts must match the arm / hand joints.
    int n_hand = 0, n_arm = 0;
    for (const auto& l : m_.links_)
      if (l.joint >= 0) (l.hand ? n_hand : n_arm)++;
    auto check_count = [&](const std::vector<double>& v, int count, const std::string& field) {
      if (!v.empty() && static_cast<int>(v.size()) != count)
        fail("config " + field + ": " + std::to_string(v.size()) + " values for " + std::to_string(count) + " joints");
    };
    check_count(c.home_hand, n_hand, "home_pose_deg.hand");
    check_count(c.preshape_hand, n_hand, "preshape.hand");
    if (n_arm > 0) check_count(c.home_arm, n_arm, "home_pose_deg.arm");
    build_pairs(c);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw InputError(file_ + ": " + what); }

  void add_link(const urdf::LinkConstSharedPtr& l, int parent, const urdf::JointConstSharedPtr& joint,
                const std::set<std::string>& hand_links) {
    const RobotConfig& c = m_.config_;
    RobotLink link;
    link.name = l->name;
    link.parent = parent;
    link.hand = hand_links.count(l->name) > 0;
    auto mit = c.margins.find(l->name);
    link.margin = mit != c.margins.end() ? mit->second : c.default_margin;
    if (joint) {
      const std::string where = "joint '" + joint->name + "'";
      link.joint_name = joint->name;
      link.origin = to_isometry(joint->parent_to_joint_origin_transform, where);
      if (joint->mimic) fail(where + ": mimic joints are not supported");
      switch (joint->type) {
        case urdf::Joint::FIXED: link.joint_type = JointType::Fixed; break;
        case urdf::Joint::REVOLUTE:
        case urdf::Joint::CONTINUOUS: link.joint_type = JointType::Revolute; break;
        case urdf::Joint::PRISMATIC: link.joint_type = JointType::Prismatic; break;
        default: fail(where + ": unsupported joint type (floating / planar)");
      }
      if (link.joint_type != JointType::Fixed) {
        const auto& a = joint->axis;
        const Eigen::Vector3d axis(a.x, a.y, a.z);
        if (!axis.allFinite() || axis.norm() < 1e-9) fail(where + ": axis missing, zero or non-finite");
        link.axis = axis.normalized();
        double lo = -std::numeric_limits<double>::infinity(), hi = -lo, vel = hi, eff = hi;
        if (joint->limits) {
          vel = joint->limits->velocity;
          eff = joint->limits->effort;
          if (joint->type != urdf::Joint::CONTINUOUS) {
            lo = joint->limits->lower;
            hi = joint->limits->upper;
          }
        } else if (joint->type != urdf::Joint::CONTINUOUS) {
          fail(where + ": missing <limit>");
        }
        if (joint->type != urdf::Joint::CONTINUOUS) {
          if (!std::isfinite(lo) || !std::isfinite(hi)) fail(where + ": non-finite joint limits");
          if (!(lo < hi)) fail(where + ": inverted or empty joint limits (lower " + fmt(lo) + " >= upper " + fmt(hi) + ")");
        }
        if (!(vel > 0)) vel = std::numeric_limits<double>::infinity();  // URDF default 0 = unspecified
        if (!(eff > 0)) eff = std::numeric_limits<double>::infinity();
        link.joint = m_.free_dof() + static_cast<int>(m_.joint_names_.size());
        m_.joint_names_.push_back(joint->name);
        limits_.push_back({lo, hi, vel, eff});
      }
    }
    const int index = static_cast<int>(m_.links_.size());
    // Collision shapes.
    int k = 0;
    for (const auto& col : l->collision_array) {
      if (!col || !col->geometry) continue;
      const std::string where = "link '" + l->name + "' collision " + std::to_string(k++);
      CollisionShape s;
      s.link = index;
      s.local = to_isometry(col->origin, where);
      s.margin = link.margin;
      s.hand = link.hand;
      switch (col->geometry->type) {
        case urdf::Geometry::SPHERE: {
          auto g = std::static_pointer_cast<const urdf::Sphere>(col->geometry);
          s.type = ShapeType::Sphere;
          s.size = Eigen::Vector3d(g->radius, 0, 0);
          break;
        }
        case urdf::Geometry::BOX: {
          auto g = std::static_pointer_cast<const urdf::Box>(col->geometry);
          s.type = ShapeType::Box;
          s.size = Eigen::Vector3d(g->dim.x, g->dim.y, g->dim.z);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          auto g = std::static_pointer_cast<const urdf::Cylinder>(col->geometry);
          s.type = ShapeType::Cylinder;
          s.size = Eigen::Vector3d(g->radius, g->length, 0);
          break;
        }
        default: fail(where + ": mesh collision geometry is not supported (use primitives)");
      }
      if (!s.size.allFinite() || (s.size.array() < 0).any() || s.size[0] <= 0)
        fail(where + ": non-finite or non-positive size");
      link.shapes.push_back(static_cast<int>(m_.shapes_.size()));
      m_.shapes_.push_back(s);
    }
    m_.links_.push_back(link);
    // Children in natural joint-name order (urdfdom keeps them in std::map order).
    std::vector<urdf::JointConstSharedPtr> joints(l->child_joints.begin(), l->child_joints.end());
    std::sort(joints.begin(), joints.end(), [](const auto& a, const auto& b) { return natural_less(a->name, b->name); });
    for (const auto& j : joints) {
      for (const auto& ch : l->child_links)
        if (ch->name == j->child_link_name) add_link(ch, index, j, hand_links);
    }
  }

  // Rigid group: a link and the links attached to it through fixed joints share a group.
  void build_pairs(const RobotConfig& c) {
    const int nl = static_cast<int>(m_.links_.size());
    std::vector<int> group(nl);
    for (int i = 0; i < nl; ++i) {
      const auto& l = m_.links_[i];
      group[i] = (l.parent >= 0 && l.joint_type == JointType::Fixed) ? group[l.parent] : i;
    }
    auto parent_group = [&](int g) { return m_.links_[g].parent >= 0 ? group[m_.links_[g].parent] : -1; };
    std::set<std::pair<int, int>> excluded;
    for (const auto& [a, b] : c.excluded_pairs) {
      const int ia = m_.find_link(a), ib = m_.find_link(b);
      if (ia >= 0 && ib >= 0) excluded.insert({std::min(ia, ib), std::max(ia, ib)});
    }
    const int ns = static_cast<int>(m_.shapes_.size());
    for (int a = 0; a < ns; ++a)
      for (int b = a + 1; b < ns; ++b) {
        const auto& sa = m_.shapes_[a];
        const auto& sb = m_.shapes_[b];
        if (!sa.hand && !sb.hand) continue;
        const int la = sa.link, lb = sb.link;
        const int ga = group[la], gb = group[lb];
        if (ga == gb || parent_group(ga) == gb || parent_group(gb) == ga) continue;
        if (excluded.count({std::min(la, lb), std::max(la, lb)})) continue;
        m_.self_pairs_.emplace_back(a, b);
      }
    m_.table_checked_.assign(ns, true);
    for (const auto& name : c.table_excluded_links) {
      const int li = m_.find_link(name);
      if (li < 0) continue;
      for (int s : m_.links_[li].shapes) m_.table_checked_[s] = false;
    }
  }

  RobotModel& m_;
  std::string file_;
  std::vector<std::array<double, 4>> limits_;
};

RobotModel RobotModel::from_string(const std::string& urdf_xml, const std::string& name, const RobotConfig& config,
                                   RobotMode mode) {
  auto urdf = urdf::parseURDF(urdf_xml);
  if (!urdf) throw InputError(name + ": not a valid URDF (urdfdom parse failed: missing limits, bad XML or a broken tree)");
  RobotModel m;
  m.mode_ = mode;
  m.name_ = urdf->getName();
  m.config_ = config;
  RobotModelBuilder(m, name).build(*urdf);
  return m;
}

RobotModel RobotModel::load(const std::filesystem::path& urdf_path, const RobotConfig& config, RobotMode mode) {
  std::ifstream in(urdf_path, std::ios::binary);
  if (!in) throw IoError(urdf_path.string() + ": cannot read URDF");
  std::stringstream ss;
  ss << in.rdbuf();
  return from_string(ss.str(), urdf_path.string(), config, mode);
}

int RobotModel::joint_index(const std::string& name) const {
  for (size_t k = 0; k < joint_names_.size(); ++k)
    if (joint_names_[k] == name) return free_dof() + static_cast<int>(k);
  throw InputError(name_ + ": unknown joint '" + name + "'");
}

int RobotModel::find_link(const std::string& name) const {
  for (size_t i = 0; i < links_.size(); ++i)
    if (links_[i].name == name) return static_cast<int>(i);
  return -1;
}

int RobotModel::link_index(const std::string& name) const {
  const int i = find_link(name);
  if (i < 0) throw InputError(name_ + ": unknown link '" + name + "'");
  return i;
}

std::vector<bool> RobotModel::hand_joints() const {
  std::vector<bool> h(dof(), false);
  for (const auto& l : links_)
    if (l.joint >= 0) h[l.joint] = l.hand;
  return h;
}

namespace {
Eigen::VectorXd fill_pose(const RobotModel& m, const std::vector<double>& arm, const std::vector<double>& hand) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.dof());
  size_t ia = 0, ih = 0;
  for (const auto& l : m.links()) {
    if (l.joint < 0) continue;
    const std::vector<double>& src = l.hand ? hand : arm;
    size_t& k = l.hand ? ih : ia;
    double v = k < src.size() ? src[k] : 0.5 * (m.lower()[l.joint] + m.upper()[l.joint]);
    if (!std::isfinite(v)) v = 0;
    q[l.joint] = v;
    ++k;
  }
  return m.clamp(q);
}
}  // namespace

Eigen::VectorXd RobotModel::home() const { return fill_pose(*this, config_.home_arm, config_.home_hand); }
Eigen::VectorXd RobotModel::preshape() const { return fill_pose(*this, config_.home_arm, config_.preshape_hand); }

Eigen::VectorXd RobotModel::clamp(const Eigen::VectorXd& q) const {
  if (q.size() != dof())
    throw InputError(name_ + ": q has " + std::to_string(q.size()) + " values, expected " + std::to_string(dof()));
  return q.cwiseMax(lower_).cwiseMin(upper_);
}

void RobotModel::set_nominal_palm_pose(const Eigen::Isometry3d& pose) {
  if (!pose.matrix().allFinite()) throw InputError(name_ + ": nominal palm pose: non-finite");
  nominal_palm_ = pose;
}

std::filesystem::path default_robot_dir() {
  if (const char* env = std::getenv("PONG_ROBOT_DIR")) return env;
#ifdef PONG_ROBOT_DIR
  return PONG_ROBOT_DIR;
#else
  return "datasets/robots";
#endif
}
std::filesystem::path default_urdf() { return default_robot_dir() / "fr3_allegro.urdf"; }
std::filesystem::path default_hand_urdf() { return default_robot_dir() / "allegro_right.urdf"; }
std::filesystem::path default_robot_config() { return default_robot_dir() / "fr3_allegro.json"; }

}  // namespace pong::grasp
