#include "grasp/grasp_json.h"

#include <cstdio>
#include <sstream>

#include "datasets/core/error.h"
#include "datasets/core/files.h"

namespace pong::grasp {
namespace {

Eigen::Matrix3Xd read_vectors(const JsonReader& r) {
  const auto rows = r.items();
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(rows.size()));
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto cells = rows[i].items();
    if (cells.size() != 3) rows[i].fail("expected 3 numbers, got " + std::to_string(cells.size()));
    for (int c = 0; c < 3; ++c) m(c, static_cast<Eigen::Index>(i)) = cells[c].number();
  }
  return m;
}

GraspSpec read_grasp(const JsonReader& g, const std::string& default_name, double unit_tol) {
  GraspSpec s;
  s.name = g.string_or("name", default_name);
  const Eigen::Matrix3Xd x = read_vectors(g.at("contacts"));
  const Eigen::Matrix3Xd n = read_vectors(g.at("normals"));
  const std::string prefix = g.field().empty() ? "" : g.field() + ".";
  if (n.cols() != x.cols())
    g.at("normals").fail("expected " + std::to_string(x.cols()) + " normals (one per contact), got " +
                         std::to_string(n.cols()));
  if (auto t1 = g.find("t1")) {
    s.contacts.points = x;
    s.contacts.normals = n;
    s.contacts.t1 = read_vectors(*t1);
    if (s.contacts.t1.cols() != x.cols())
      t1->fail("expected " + std::to_string(x.cols()) + " vectors (one per contact), got " +
               std::to_string(s.contacts.t1.cols()));
    if (auto t2 = g.find("t2")) {
      s.contacts.t2 = read_vectors(*t2);
      if (s.contacts.t2.cols() != x.cols())
        t2->fail("expected " + std::to_string(x.cols()) + " vectors (one per contact), got " +
                 std::to_string(s.contacts.t2.cols()));
    } else {
      s.contacts.t2.resize(3, x.cols());
      for (int i = 0; i < x.cols(); ++i)
        s.contacts.t2.col(i) = Eigen::Vector3d(n.col(i)).cross(Eigen::Vector3d(s.contacts.t1.col(i)));
    }
  } else {
    if (g.has("t2")) g.at("t2").fail("given without t1");
    s.contacts = make_contacts(x, n);
  }
  try {
    s.contacts.check(unit_tol);
  } catch (const InputError& e) {
    throw InputError(g.file() + ": " + prefix + e.what());
  }
  if (auto sg = g.find("sigmas")) {
    const auto rows = sg->items();
    if (static_cast<Eigen::Index>(rows.size()) != x.cols())
      sg->fail("expected " + std::to_string(x.cols()) + " pairs (one per contact), got " + std::to_string(rows.size()));
    Eigen::Matrix2Xd m(2, x.cols());
    for (size_t i = 0; i < rows.size(); ++i) {
      const auto cells = rows[i].items();
      if (cells.size() != 2) rows[i].fail("expected [sigma1, sigma2], got " + std::to_string(cells.size()) + " numbers");
      for (int c = 0; c < 2; ++c) {
        const double v = cells[c].number();
        if (!(v > 0.0)) cells[c].fail("must be > 0, got " + std::to_string(v));
        m(c, static_cast<Eigen::Index>(i)) = v;
      }
    }
    s.sigmas = m;
  } else if (auto one = g.find("sigma")) {
    const double v = one->number();
    if (!(v > 0.0)) one->fail("must be > 0, got " + std::to_string(v));
    s.sigmas = Eigen::Matrix2Xd::Constant(2, x.cols(), v);
  }
  return s;
}

Json vectors_json(const Eigen::MatrixXd& m) {
  Json a = Json::array();
  for (int c = 0; c < m.cols(); ++c) {
    Json v = Json::array();
    for (int r = 0; r < m.rows(); ++r) v.push_back(m(r, c));
    a.push_back(v);
  }
  return a;
}

}  // namespace

GraspFile parse_grasp_json(const std::string& text, const std::string& name) {
  const JsonReader root = JsonReader::from_string(text, name);
  if (!root.raw().is_object()) root.fail("expected a JSON object (a grasp or {\"grasps\": [...]})");
  GraspFile f;
  if (root.has("mu")) f.pyramid.mu = root.at("mu").number();
  if (root.has("n_s")) f.pyramid.n_s = static_cast<int>(root.at("n_s").integer());
  if (root.has("K")) f.pong.K = static_cast<int>(root.at("K").integer());
  if (root.has("nodes")) f.pong.nodes = static_cast<int>(root.at("nodes").integer());
  if (root.has("torque_origin")) f.pyramid.torque_origin = root.at("torque_origin").vector(3);
  if (root.has("torque_scale")) f.pyramid.torque_scale = root.at("torque_scale").number();
  try {
    f.pyramid.check();
    f.pong.check();
  } catch (const InputError& e) {
    throw InputError(name + ": " + e.what());
  }
  if (root.has("grasps")) {
    const auto items = root.at("grasps").items();
    if (items.empty()) root.at("grasps").fail("no grasps");
    for (size_t i = 0; i < items.size(); ++i)
      f.grasps.push_back(read_grasp(items[i], "grasp " + std::to_string(i), f.pyramid.unit_tolerance));
  } else {
    f.grasps.push_back(read_grasp(root, "grasp 0", f.pyramid.unit_tolerance));
  }
  return f;
}

GraspFile read_grasp_file(const std::filesystem::path& path) {
  return parse_grasp_json(read_file(path), path.string());
}

std::vector<GraspMetrics> evaluate_grasps(const GraspFile& file, const EvalSettings& st) {
  std::vector<GraspMetrics> out;
  PongEvaluator ev(file.pong, file.pyramid);
  for (size_t g = 0; g < file.grasps.size(); ++g) {
    const GraspSpec& s = file.grasps[g];
    GraspMetrics m;
    m.name = s.name;
    m.n_f = s.contacts.size();
    m.min_weight = min_weight(s.contacts, file.pyramid, MinWeightOptions{}, false);
    m.ferrari_canny = ferrari_canny_l1(s.contacts, file.pyramid);
    std::optional<Eigen::Matrix2Xd> sig = s.sigmas;
    if (!sig && st.sigma) sig = Eigen::Matrix2Xd::Constant(2, m.n_f, *st.sigma);
    if (sig) {
      m.pong = ev.evaluate(s.contacts, *sig, st.gradient);
      if (st.mc_samples > 0) {
        MonteCarloOptions mo;
        mo.samples = st.mc_samples;
        std::mt19937_64 rng(st.seed + g);
        m.monte_carlo = monte_carlo_pfc(s.contacts, *sig, file.pyramid, mo, rng);
      }
    }
    out.push_back(std::move(m));
  }
  return out;
}

Json metrics_to_json(const GraspFile& file, const EvalSettings& st, const std::vector<GraspMetrics>& metrics) {
  Json root;
  root["settings"] = {{"mu", file.pyramid.mu},
                      {"n_s", file.pyramid.n_s},
                      {"K", file.pong.K},
                      {"nodes", file.pong.nodes},
                      {"torque_origin", {file.pyramid.torque_origin.x(), file.pyramid.torque_origin.y(),
                                         file.pyramid.torque_origin.z()}},
                      {"torque_scale", file.pyramid.torque_scale},
                      {"mc_samples", st.mc_samples},
                      {"seed", st.seed}};
  Json arr = Json::array();
  for (const GraspMetrics& m : metrics) {
    Json g;
    g["name"] = m.name;
    g["n_f"] = m.n_f;
    g["min_weight"] = {{"l_star", m.min_weight.l_star},
                       {"lbar_star", m.min_weight.lbar_star},
                       {"force_closure", m.min_weight.force_closure},
                       {"degenerate", m.min_weight.degenerate},
                       {"reason", m.min_weight.reason}};
    g["ferrari_canny_l1"] = {{"epsilon", m.ferrari_canny.epsilon},
                             {"force_closure", m.ferrari_canny.force_closure},
                             {"facets", m.ferrari_canny.num_facets},
                             {"reason", m.ferrari_canny.reason}};
    if (m.pong) {
      const PongResult& p = *m.pong;
      Json pj = {{"L_fc", p.L},
                 {"status", to_string(p.status)},
                 {"reason", p.reason},
                 {"lbar_star", p.lbar_star},
                 {"per_finger", to_json_vector(p.per_finger)},
                 {"theta", vectors_json(p.theta)},
                 {"degenerate_vlps", p.degenerate_vlps}};
      if (p.has_gradient) {
        pj["gradient_valid"] = p.gradient_valid;
        pj["gradient_note"] = p.gradient_note;
        pj["gradient"] = {{"x", vectors_json(p.gradient.x)},
                          {"n", vectors_json(p.gradient.n)},
                          {"t1", vectors_json(p.gradient.t1)},
                          {"t2", vectors_json(p.gradient.t2)},
                          {"sigma", vectors_json(p.gradient.sigma)}};
      }
      g["pong"] = pj;
    } else {
      g["pong"] = nullptr;
    }
    if (m.monte_carlo) {
      g["monte_carlo"] = {{"p", m.monte_carlo->p},
                          {"standard_error", m.monte_carlo->standard_error},
                          {"samples", m.monte_carlo->samples},
                          {"hits", m.monte_carlo->hits},
                          {"strict", true}};
    } else {
      g["monte_carlo"] = nullptr;
    }
    arr.push_back(g);
  }
  root["grasps"] = arr;
  return root;
}

std::string metrics_table(const std::vector<GraspMetrics>& metrics) {
  std::ostringstream s;
  char line[512];
  std::snprintf(line, sizeof line, "%-20s %3s %4s %11s %9s %11s %10s %14s  %s\n", "grasp", "n_f", "FC", "l*", "lbar*",
                "FC-L1", "L_fc", "MC P_fc", "note");
  s << line;
  for (const GraspMetrics& m : metrics) {
    char lfc[32] = "-", mc[48] = "-";
    std::string note = m.min_weight.force_closure ? "" : m.min_weight.reason;
    if (m.pong) {
      std::snprintf(lfc, sizeof lfc, "%.6f", m.pong->L);
      if (!m.pong->reason.empty()) note = m.pong->reason;
      else if (m.pong->has_gradient && !m.pong->gradient_valid) note = "gradient not unique: " + m.pong->gradient_note;
    } else {
      note = note.empty() ? "no sigmas: PONG skipped" : note;
    }
    if (m.monte_carlo) std::snprintf(mc, sizeof mc, "%.4f+-%.4f", m.monte_carlo->p, m.monte_carlo->standard_error);
    std::snprintf(line, sizeof line, "%-20.20s %3d %4s %11.8f %9.6f %11.8f %10s %14s  %s\n", m.name.c_str(), m.n_f,
                  m.min_weight.force_closure ? "yes" : "no", m.min_weight.l_star, m.min_weight.lbar_star,
                  m.ferrari_canny.epsilon, lfc, mc, note.c_str());
    s << line;
  }
  return s.str();
}

}  // namespace pong::grasp
