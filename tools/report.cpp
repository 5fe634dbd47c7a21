#include "tools/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "capture/plan.h"
#include "capture/renderer.h"
#include "capture/transforms.h"
#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/core/json_io.h"
#include "datasets/mesh_io.h"

namespace pong::tools {
namespace {

namespace fs = std::filesystem;

// ------------------------------------------------------------------------------------- HTML bits

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string base64(const std::vector<uchar>& bytes) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string o;
  o.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t n = (uint32_t(bytes[i]) << 16) | (i + 1 < bytes.size() ? uint32_t(bytes[i + 1]) << 8 : 0) |
                       (i + 2 < bytes.size() ? uint32_t(bytes[i + 2]) : 0);
    o += t[(n >> 18) & 63];
    o += t[(n >> 12) & 63];
    o += i + 1 < bytes.size() ? t[(n >> 6) & 63] : '=';
    o += i + 2 < bytes.size() ? t[n & 63] : '=';
  }
  return o;
}

// An <img> with the image (BGR or grey cv::Mat) embedded as a base64 PNG.
std::string img_tag(const cv::Mat& m, const std::string& alt, const std::string& title = "") {
  std::vector<uchar> png;
  if (m.empty() || !cv::imencode(".png", m, png)) return "<p class=note>(image could not be encoded: " + escape(alt) + ")</p>";
  return "<img alt=\"" + escape(alt) + "\" title=\"" + escape(title.empty() ? alt : title) +
         "\" src=\"data:image/png;base64," + base64(png) + "\">";
}

std::string note(const std::string& text) { return "<p class=note>" + escape(text) + "</p>\n"; }

std::string fmt(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

// A figure value for a table cell: numbers with 4 significant digits, short arrays inline.
std::string cell(const Json& v) {
  if (v.is_number_float()) return fmt(v.get<double>());
  if (v.is_number()) return v.dump();
  if (v.is_string()) return escape(v.get<std::string>());
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_null()) return "&ndash;";
  if (v.is_array() && v.size() <= 4) {
    std::string s;
    for (const auto& e : v) s += (s.empty() ? "" : " x ") + cell(e);
    return s;
  }
  return escape(v.dump().substr(0, 120));
}

cv::Mat read_bgr(const fs::path& p) { return fs::exists(p) ? cv::imread(p.string(), cv::IMREAD_COLOR) : cv::Mat(); }

cv::Mat fit_width(const cv::Mat& m, int w) {
  if (m.empty() || m.cols == w) return m;
  cv::Mat o;
  cv::resize(m, o, cv::Size(w, std::max(1, int(std::lround(double(m.rows) * w / m.cols)))), 0, 0, cv::INTER_AREA);
  return o;
}

// Thumbnails in rows of `per_row` on a white sheet.
cv::Mat contact_sheet(const std::vector<cv::Mat>& images, int thumb, int per_row) {
  if (images.empty()) return {};
  const int rows = (int(images.size()) + per_row - 1) / per_row, gap = 4;
  cv::Mat sheet(rows * (thumb + gap) + gap, per_row * (thumb + gap) + gap, CV_8UC3, cv::Scalar(255, 255, 255));
  for (size_t i = 0; i < images.size(); ++i) {
    cv::Mat t;
    const double s = double(thumb) / std::max(images[i].cols, images[i].rows);
    cv::resize(images[i], t, cv::Size(std::max(1, int(images[i].cols * s)), std::max(1, int(images[i].rows * s))), 0, 0,
               cv::INTER_AREA);
    const int x = gap + int(i % per_row) * (thumb + gap), y = gap + int(i / per_row) * (thumb + gap);
    t.copyTo(sheet(cv::Rect(x, y, t.cols, t.rows)));
  }
  return sheet;
}

// ----------------------------------------------------------------------------------- mesh views

// A colour map from dark blue through green to yellow (viridis-like anchors), t in [0, 1]; RGB.
Eigen::Vector3f ramp(double t) {
  static const float a[5][3] = {{0.267f, 0.005f, 0.329f}, {0.230f, 0.322f, 0.546f}, {0.128f, 0.567f, 0.551f},
                                {0.369f, 0.789f, 0.383f}, {0.993f, 0.906f, 0.144f}};
  t = std::clamp(t, 0.0, 1.0) * 4;
  const int i = std::min(3, int(t));
  const float f = float(t - i);
  return {a[i][0] * (1 - f) + a[i + 1][0] * f, a[i][1] * (1 - f) + a[i + 1][1] * f, a[i][2] * (1 - f) + a[i + 1][2] * f};
}

// Distinct colours for pieces: hues spaced by the golden angle.
Eigen::Vector3f piece_colour(int i) {
  const double h = std::fmod(i * 0.618033988749895, 1.0) * 6, s = 0.65, v = 0.95;
  const int k = int(h);
  const double f = h - k, p = v * (1 - s), q = v * (1 - s * f), u = v * (1 - s * (1 - f));
  double r = v, g = u, b = p;
  switch (k % 6) {
    case 0: r = v, g = u, b = p; break;
    case 1: r = q, g = v, b = p; break;
    case 2: r = p, g = v, b = u; break;
    case 3: r = p, g = q, b = v; break;
    case 4: r = u, g = p, b = v; break;
    default: r = v, g = p, b = q;
  }
  // Renderer albedo is linear RGB; squaring approximates sRGB -> linear so the pieces stay saturated.
  return {float(r * r), float(g * g), float(b * b)};
}

// Three views of a coloured mesh (azimuths 30, 150, 270 degrees, 30 degrees up), side by side.
cv::Mat mesh_views(const TriangleMesh& mesh, int px) {
  capture::RenderOptions ro;
  ro.table = false;
  ro.shadows = false;
  ro.samples_per_pixel = 4;
  ro.background = {1.0f, 1.0f, 1.0f};
  ro.ambient = 0.35;
  const capture::Renderer renderer(mesh, ro);
  const Eigen::Vector3d lo = mesh.bbox_min(), hi = mesh.bbox_max(), centre = 0.5 * (lo + hi);
  const double fov = 35.0 * M_PI / 180, radius = 0.5 * (hi - lo).norm() / std::sin(0.5 * fov) * 0.8;
  capture::Intrinsics in;
  in.width = in.height = px;
  in.fx = in.fy = 0.5 * px / std::tan(0.5 * fov);
  in.cx = in.cy = 0.5 * px;
  std::vector<cv::Mat> views;
  for (double az_deg : {30.0, 150.0, 270.0}) {
    const double az = az_deg * M_PI / 180, el = 30.0 * M_PI / 180;
    const Eigen::Vector3d eye =
        centre + radius * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    const capture::RenderedView v = renderer.render(in, capture::look_at(eye, centre));
    cv::Mat rgb(v.rgb.height, v.rgb.width, CV_8UC3, const_cast<uint8_t*>(v.rgb.data.data())), bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    views.push_back(bgr);
  }
  cv::Mat row;
  cv::hconcat(views, row);
  return row;
}

// ------------------------------------------------------------------------------------- sections

struct Ctx {
  fs::path run;
  Json run_json;
  ReportOptions o;
};

std::string summary_section(const Ctx& c) {
  const Json& j = c.run_json;
  std::ostringstream h;
  h << "<h2>Run summary</h2>\n";
  if (j.contains("failure"))
    h << "<div class=failure><b>Run failed</b> &mdash; " << escape(j["failure"].get<std::string>()) << "</div>\n";
  h << "<table class=kv><tr><th>run directory</th><td>" << escape(fs::absolute(c.run).string()) << "</td></tr>";
  for (const char* k : {"status", "started", "updated", "seed", "threads", "total_seconds"})
    if (j.contains(k)) h << "<tr><th>" << k << "</th><td>" << cell(j[k]) << "</td></tr>";
  if (j.contains("config")) {
    const Json& cfg = j["config"];
    if (cfg.contains("capture_from")) h << "<tr><th>capture</th><td>" << cell(cfg["capture_from"]) << "</td></tr>";
    else if (cfg.contains("object")) h << "<tr><th>object</th><td>" << cell(cfg["object"]) << "</td></tr>";
  }
  if (j.contains("versions"))
    for (auto it = j["versions"].begin(); it != j["versions"].end(); ++it)
      h << "<tr><th>" << escape(it.key()) << "</th><td>" << cell(it.value()) << "</td></tr>";
  h << "</table>\n<table class=stages><tr><th>stage</th><th>status</th><th>time (s)</th><th>figures</th></tr>\n";
  if (j.contains("stages") && j["stages"].is_object()) {
    // Pipeline order (a JSON object's keys come back sorted), then any other stage names.
    std::vector<std::string> order;
    for (const char* k : {"capture", "reconstruct", "surface", "grasp", "execute"})
      if (j["stages"].contains(k)) order.push_back(k);
    for (auto it = j["stages"].begin(); it != j["stages"].end(); ++it)
      if (std::find(order.begin(), order.end(), it.key()) == order.end()) order.push_back(it.key());
    for (const std::string& name : order) {
      const Json& s = j["stages"][name];
      const std::string status = s.value("status", "?");
      h << "<tr class=\"" << escape(status) << "\"><td>" << escape(name) << "</td><td>" << escape(status) << "</td><td>"
        << fmt(s.value("seconds", 0.0), 3) << "</td><td>";
      if (s.contains("figures") && s["figures"].is_object())
        for (auto f = s["figures"].begin(); f != s["figures"].end(); ++f)
          h << "<span class=fig>" << escape(f.key()) << " = <b>" << cell(f.value()) << "</b></span> ";
      if (s.contains("error")) h << "<div class=error>" << escape(s["error"].get<std::string>()) << "</div>";
      h << "</td></tr>\n";
    }
  }
  h << "</table>\n";
  return h.str();
}

fs::path capture_dir(const Ctx& c) {
  const Json& cfg = c.run_json.value("config", Json::object());
  if (cfg.contains("capture_from") && cfg["capture_from"].is_string()) return cfg["capture_from"].get<std::string>();
  return c.run / "capture";
}

std::string capture_section(const Ctx& c, const std::optional<capture::Capture>& cap) {
  std::ostringstream h;
  h << "<h2>Capture</h2>\n";
  if (!cap) return h.str() + note("No capture readable at " + capture_dir(c).string() + ".");
  std::vector<cv::Mat> imgs;
  const size_t n = cap->frames.size(), step = std::max<size_t>(1, (n + c.o.max_contact_images - 1) / c.o.max_contact_images);
  for (size_t i = 0; i < n; i += step) {
    cv::Mat m = read_bgr(cap->frames[i].image_path);
    if (!m.empty()) imgs.push_back(m);
  }
  h << "<p>" << n << " frames (" << escape(cap->layout) << ")" << (step > 1 ? ", one in " + std::to_string(step) + " shown" : "")
    << ".</p>\n";
  if (imgs.empty()) return h.str() + note("The capture's images could not be read.");
  h << img_tag(contact_sheet(imgs, c.o.thumbnail_px, 8), "capture contact sheet") << "\n";
  return h.str();
}

// The ground truth the fit compares against: with masks, the image composited over the background.
cv::Mat ground_truth(const capture::Frame& f, bool masks, const cv::Vec3b& background_bgr) {
  cv::Mat img = read_bgr(f.image_path);
  if (img.empty() || !masks || !f.mask_path) return img;
  const cv::Mat mask = cv::imread(f.mask_path->string(), cv::IMREAD_GRAYSCALE);
  if (mask.size() != img.size()) return img;
  img.setTo(cv::Scalar(background_bgr[0], background_bgr[1], background_bgr[2]), mask < 128);
  return img;
}

std::string reconstruct_section(const Ctx& c, const std::optional<capture::Capture>& cap) {
  std::ostringstream h;
  h << "<h2>Reconstruction</h2>\n";
  const fs::path dir = c.run / "reconstruct";
  if (!fs::exists(dir / "metrics.json")) return h.str() + note("Not run yet (no reconstruct/metrics.json).");
  Json m;
  try {
    m = JsonReader::from_file(dir / "metrics.json").raw();
  } catch (const Error& e) {
    return h.str() + note(e.what());
  }
  const Json& ho = m.value("heldout", Json::object());
  h << "<p>Held-out mean PSNR <b>" << cell(ho.value("psnr_db", Json(nullptr))) << " dB</b>, SSIM <b>"
    << cell(ho.value("ssim", Json(nullptr))) << "</b> over " << cell(m.value("heldout_views", Json(0)))
    << " views; renders (left) beside ground truth (right).</p>\n<div class=grid>\n";
  cv::Vec3b bg(255, 255, 255);
  try {
    const Json g = JsonReader::from_file(dir / "grid.json").raw();
    const auto b = g.at("render").at("background");
    bg = cv::Vec3b(uchar(std::lround(255 * b[2].get<double>())), uchar(std::lround(255 * b[1].get<double>())),
                   uchar(std::lround(255 * b[0].get<double>())));
  } catch (const std::exception&) {
  }
  int shown = 0;
  for (const auto& v : ho.value("views", Json::array())) {
    if (shown >= c.o.max_heldout_views) break;
    const int frame = v.value("frame", -1);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04d.png", frame);
    cv::Mat render = read_bgr(dir / "renders" / name);
    if (render.empty()) continue;
    cv::Mat gt;
    if (cap && frame >= 0 && frame < int(cap->frames.size())) gt = ground_truth(cap->frames[frame], m.value("masks", false), bg);
    cv::Mat pair = render;
    if (!gt.empty()) {
      if (gt.size() != render.size()) cv::resize(gt, gt, render.size());
      cv::hconcat(render, gt, pair);
    }
    h << "<figure>" << img_tag(fit_width(pair, 2 * 160), std::string("held-out ") + name) << "<figcaption>frame " << frame
      << ": PSNR " << cell(v.value("psnr_db", Json(nullptr))) << " dB, SSIM " << cell(v.value("ssim", Json(nullptr)))
      << "</figcaption></figure>\n";
    ++shown;
  }
  h << "</div>\n";
  std::vector<cv::Mat> orbit;
  for (int i = 0; i < 64; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "orbit_%03d.png", i);
    cv::Mat o = read_bgr(dir / "renders" / name);
    if (o.empty()) break;
    orbit.push_back(o);
  }
  if (!orbit.empty()) h << "<h3>Novel views (orbit)</h3>\n" << img_tag(contact_sheet(orbit, 160, 8), "orbit renders") << "\n";
  return h.str();
}

std::string surface_section(const Ctx& c) {
  std::ostringstream h;
  h << "<h2>Surface</h2>\n";
  const fs::path dir = c.run / "surface";
  if (!fs::exists(dir / "curvature.ply")) return h.str() + note("Not run yet (no surface/curvature.ply).");
  try {
    const Json s = JsonReader::from_file(dir / "surface.json").raw();
    const Json& lv = s.value("level", Json::object());
    h << "<p>Level <b>" << cell(lv.value("value", Json(nullptr))) << "</b> (" << cell(lv.value("method", Json(""))) << ": "
      << cell(lv.value("reason", Json(""))) << "); mesh " << cell(s["mesh"].value("faces", Json(0))) << " triangles, "
      << "watertight " << cell(s["mesh"].value("watertight", Json(false))) << ".</p>\n";
  } catch (const std::exception& e) {
    h << note(std::string("surface.json: ") + e.what());
  }
  try {
    TriangleMesh mesh = datasets::read_mesh(dir / "curvature.ply");
    const auto s1 = mesh.vertex_scalars.find("sigma1"), s2 = mesh.vertex_scalars.find("sigma2");
    if (s1 == mesh.vertex_scalars.end() || s2 == mesh.vertex_scalars.end())
      throw InputError("curvature.ply: no sigma1/sigma2 vertex properties");
    Eigen::VectorXf sig = s1->second.cwiseMax(s2->second);
    // Colour range: 2nd to 98th percentile, so a few extreme vertices do not flatten the map.
    std::vector<float> sorted(sig.data(), sig.data() + sig.size());
    std::sort(sorted.begin(), sorted.end());
    const double lo = sorted[size_t(0.02 * (sorted.size() - 1))], hi = sorted[size_t(0.98 * (sorted.size() - 1))];
    mesh.colors.resize(mesh.num_vertices(), 3);
    for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
      const Eigen::Vector3f rgb = ramp(hi > lo ? (sig[i] - lo) / (hi - lo) : 0.5);
      mesh.colors.row(i) = rgb.array().square().matrix().transpose();  // sRGB-ish -> linear albedo
    }
    mesh.vertex_scalars.clear();
    h << "<h3>Mesh coloured by &sigma; = max(&sigma;<sub>1</sub>, &sigma;<sub>2</sub>) (eq. 12)</h3>\n"
      << img_tag(mesh_views(mesh, c.o.mesh_view_px), "mesh coloured by sigma") << "\n<div class=legend><span>" << fmt(lo, 3)
      << "</span><span class=bar></span><span>" << fmt(hi, 3) << "</span> (2nd&ndash;98th percentile of "
      << mesh.num_vertices() << " vertices)</div>\n";
  } catch (const std::exception& e) {
    h << note(std::string("mesh view: ") + e.what());
  }
  const fs::path hulls = dir / "hulls";
  if (!fs::exists(hulls / "decomposition.json")) return h.str() + note("No convex decomposition (surface/hulls/).");
  try {
    const Json d = JsonReader::from_file(hulls / "decomposition.json").raw();
    TriangleMesh all;
    std::vector<Eigen::RowVector3d> v;
    std::vector<Eigen::RowVector3i> f;
    std::vector<Eigen::RowVector3f> col;
    int k = 0;
    for (const auto& hull : d.at("hulls")) {
      const TriangleMesh p = datasets::read_mesh(hulls / hull.at("obj").get<std::string>());
      const int base = int(v.size());
      const Eigen::Vector3f pc = piece_colour(k++);
      for (Eigen::Index i = 0; i < p.num_vertices(); ++i) {
        v.push_back(p.vertices.row(i));
        col.push_back(pc.transpose());
      }
      for (Eigen::Index i = 0; i < p.num_faces(); ++i) f.push_back(p.faces.row(i).array() + base);
    }
    if (f.empty()) throw InputError("decomposition.json lists no pieces");
    all.vertices.resize(Eigen::Index(v.size()), 3);
    all.colors.resize(Eigen::Index(v.size()), 3);
    all.faces.resize(Eigen::Index(f.size()), 3);
    for (size_t i = 0; i < v.size(); ++i) all.vertices.row(Eigen::Index(i)) = v[i], all.colors.row(Eigen::Index(i)) = col[i];
    for (size_t i = 0; i < f.size(); ++i) all.faces.row(Eigen::Index(i)) = f[i];
    h << "<h3>Convex pieces (" << k << ", " << escape(d.value("method", std::string("?"))) << ")</h3>\n<p>excess volume "
      << cell(d.value("excess_volume_pct", Json(nullptr))) << " %, missing volume "
      << cell(d.value("missing_volume_pct", Json(nullptr))) << " % (of the mesh volume); mesh surface uncovered up to "
      << cell(d.value("uncovered_pct_of_diagonal", Json(nullptr))) << " %, piece surface outside up to "
      << cell(d.value("outside_pct_of_diagonal", Json(nullptr))) << " % of the diagonal.</p>\n"
      << img_tag(mesh_views(all, c.o.mesh_view_px), "convex pieces") << "\n";
  } catch (const std::exception& e) {
    h << note(std::string("convex pieces: ") + e.what());
  }
  return h.str();
}

// Every PNG directly in `dir` (sorted), at most `max`.
std::vector<fs::path> pngs(const fs::path& dir, int max) {
  std::vector<fs::path> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".png") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  if (int(out.size()) > max) out.resize(size_t(max));
  return out;
}

std::string grasp_section(const Ctx& c) {
  std::ostringstream h;
  h << "<h2>Grasps</h2>\n";
  const fs::path file = c.run / "grasp" / "grasps.json";
  if (!fs::exists(file)) return h.str() + note("The grasp stage has not run (no grasp/grasps.json): the ranked grasps, their metrics and previews appear here when it has.");
  try {
    const Json j = JsonReader::from_file(file).raw();
    const Json grasps = j.is_array() ? j : j.value("grasps", Json::array());
    // Columns: the scalar fields of the grasps (numbers, strings, booleans), in first-seen order.
    std::vector<std::string> cols;
    for (const auto& g : grasps)
      for (auto it = g.begin(); g.is_object() && it != g.end(); ++it)
        if (it.value().is_primitive() && std::find(cols.begin(), cols.end(), it.key()) == cols.end()) cols.push_back(it.key());
    h << "<p>" << grasps.size() << " grasps";
    if (j.is_object())
      for (auto it = j.begin(); it != j.end(); ++it)
        if (it.value().is_primitive()) h << ", " << escape(it.key()) << " = " << cell(it.value());
    h << ".</p>\n<table class=stages><tr><th>#</th>";
    for (const auto& col : cols) h << "<th>" << escape(col) << "</th>";
    h << "</tr>\n";
    int i = 0;
    for (const auto& g : grasps) {
      if (i >= 20) break;
      h << "<tr><td>" << i++ << "</td>";
      for (const auto& col : cols) h << "<td>" << (g.contains(col) ? cell(g[col]) : "") << "</td>";
      h << "</tr>\n";
    }
    h << "</table>\n";
  } catch (const std::exception& e) {
    h << note(std::string("grasps.json: ") + e.what());
  }
  for (const auto& p : pngs(c.run / "grasp", 8)) h << "<figure>" << img_tag(fit_width(read_bgr(p), 320), p.filename().string()) << "<figcaption>" << escape(p.filename().string()) << "</figcaption></figure>\n";
  return h.str();
}

// trajectory.csv (header "t, name, ..."): every column against t, drawn with OpenCV.
cv::Mat trajectory_plot(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  // The exporter's header comments ("# units ...", trajectory_export.h) come before the column names.
  do {
    if (!std::getline(in, line)) return {};
  } while (!line.empty() && line[0] == '#');
  std::vector<std::string> names;
  std::stringstream hs(line);
  for (std::string n; std::getline(hs, n, ',');) names.push_back(n);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::stringstream ls(line);
    for (std::string v; std::getline(ls, v, ',');) r.push_back(std::atof(v.c_str()));
    if (r.size() == names.size()) rows.push_back(r);
  }
  if (rows.size() < 2 || names.size() < 2) return {};
  double t0 = rows.front()[0], t1 = rows.back()[0], lo = 1e300, hi = -1e300;
  for (const auto& r : rows)
    for (size_t k = 1; k < r.size(); ++k) lo = std::min(lo, r[k]), hi = std::max(hi, r[k]);
  if (!(t1 > t0)) t1 = t0 + 1;
  if (!(hi > lo)) hi = lo + 1;
  const int W = 900, H = 360, L = 60, B = 30;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::rectangle(img, cv::Point(L, 10), cv::Point(W - 10, H - B), cv::Scalar(0, 0, 0));
  auto px = [&](double t, double y) {
    return cv::Point(L + int((t - t0) / (t1 - t0) * (W - 10 - L)), H - B - int((y - lo) / (hi - lo) * (H - B - 10)));
  };
  for (size_t k = 1; k < names.size(); ++k) {
    const Eigen::Vector3f pc = piece_colour(int(k));
    const cv::Scalar colour(255 * std::sqrt(pc[2]) * 0.8, 255 * std::sqrt(pc[1]) * 0.8, 255 * std::sqrt(pc[0]) * 0.8);
    for (size_t i = 1; i < rows.size(); ++i)
      cv::line(img, px(rows[i - 1][0], rows[i - 1][k]), px(rows[i][0], rows[i][k]), colour, 1, cv::LINE_AA);
  }
  cv::putText(img, fmt(hi, 3), cv::Point(4, 20), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0));
  cv::putText(img, fmt(lo, 3), cv::Point(4, H - B), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0));
  cv::putText(img, "t = " + fmt(t0, 3) + " .. " + fmt(t1, 3) + " s", cv::Point(L, H - 8), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0));
  return img;
}

std::string execute_section(const Ctx& c) {
  std::ostringstream h;
  h << "<h2>Execution</h2>\n";
  const fs::path dir = c.run / "execute";
  if (!fs::is_directory(dir))
    return h.str() + note("The execute stage has not run (no execute/): the trajectory plot, the simulation's figures and frames appear here when it has.");
  if (fs::exists(dir / "trajectory.csv")) {
    const cv::Mat plot = trajectory_plot(dir / "trajectory.csv");
    h << "<h3>Trajectory (every joint against time)</h3>\n"
      << (plot.empty() ? note("trajectory.csv has too few rows to plot") : img_tag(plot, "trajectory plot") + "\n");
  } else {
    h << note("No execute/trajectory.csv.");
  }
  if (fs::exists(dir / "sim.json")) {
    try {
      const Json s = JsonReader::from_file(dir / "sim.json").raw();
      h << "<table class=kv>";
      for (auto it = s.begin(); s.is_object() && it != s.end(); ++it)
        if (it.value().is_primitive()) h << "<tr><th>" << escape(it.key()) << "</th><td>" << cell(it.value()) << "</td></tr>";
      h << "</table>\n";
    } catch (const std::exception& e) {
      h << note(std::string("sim.json: ") + e.what());
    }
  }
  std::vector<cv::Mat> frames;
  // Frames: execute/frames/ or the per-run folders' frames/ (the first folder named frames that has PNGs).
  std::vector<fs::path> frame_files = pngs(dir / "frames", c.o.max_sim_frames);
  if (frame_files.empty()) {
    std::vector<fs::path> dirs;
    for (const auto& e : fs::recursive_directory_iterator(dir))
      if (e.is_directory() && e.path().filename() == "frames") dirs.push_back(e.path());
    std::sort(dirs.begin(), dirs.end());
    for (const auto& d : dirs)
      if (frame_files.empty()) frame_files = pngs(d, c.o.max_sim_frames);
  }
  for (const auto& p : frame_files) {
    cv::Mat m = read_bgr(p);
    if (!m.empty()) frames.push_back(m);
  }
  if (!frames.empty()) h << "<h3>Simulation frames</h3>\n" << img_tag(contact_sheet(frames, 200, 4), "simulation frames") << "\n";
  return h.str();
}

const char* kStyle = R"(body{font-family:sans-serif;margin:24px;color:#222;max-width:1240px}
h1{font-size:22px}h2{font-size:18px;border-bottom:2px solid #446;padding-bottom:4px;margin-top:28px}h3{font-size:15px}
table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:left;vertical-align:top;font-size:13px}
th{background:#e8eaf2}tr.done td:nth-child(2){background:#cfeccf}tr.failed td:nth-child(2){background:#f5c6c6}
tr.kept td:nth-child(2){background:#dde8f5}tr.skipped td:nth-child(2){background:#eee}
.fig{display:inline-block;margin-right:10px;white-space:nowrap}.failure{background:#f5c6c6;border:1px solid #c33;padding:8px;margin:8px 0}
.error{color:#a00}.note{color:#666;font-style:italic}figure{display:inline-block;margin:4px}figcaption{font-size:12px}
img{image-rendering:auto;max-width:100%}.legend span{display:inline-block;vertical-align:middle;margin:0 6px;font-size:12px}
.legend .bar{width:240px;height:12px;background:linear-gradient(to right,#440154,#3b528b,#21918c,#5ec962,#fde725)})";

}  // namespace

fs::path write_report(const fs::path& run_dir, const ReportOptions& options) {
  Ctx c;
  c.run = run_dir;
  c.o = options;
  const fs::path rj = run_dir / "run.json";
  if (!fs::exists(rj)) throw InputError(rj.string() + ": missing (not a run directory, or no stage has run)");
  c.run_json = JsonReader::from_file(rj).raw();
  std::optional<capture::Capture> cap;
  try {
    cap = capture::read_capture(capture_dir(c));
  } catch (const Error&) {
  }
  const std::string name = fs::absolute(run_dir).lexically_normal().filename().string();
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8><title>pong run " << escape(name) << "</title><style>" << kStyle
    << "</style></head><body>\n<h1>pong run: " << escape(name) << "</h1>\n"
    << summary_section(c) << capture_section(c, cap) << reconstruct_section(c, cap) << surface_section(c) << grasp_section(c)
    << execute_section(c) << "</body></html>\n";
  const fs::path out = run_dir / "report.html";
  write_file_atomic(out, h.str());
  return out;
}

}  // namespace pong::tools
