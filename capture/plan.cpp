#include "capture/plan.h"

#include <cmath>
#include <numbers>

#include "datasets/core/error.h"

namespace pong::capture {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Splits `total` views over rings in proportion to their circumference (largest remainder, ties
// to the lower ring), at least one per ring (check() guarantees total >= rings).
std::vector<int> views_per_ring(const std::vector<double>& elevations_deg, int total) {
  const size_t n = elevations_deg.size();
  std::vector<double> share(n);
  double sum = 0;
  for (size_t i = 0; i < n; ++i) sum += share[i] = std::max(0.05, std::cos(elevations_deg[i] * kDeg));
  std::vector<int> count(n);
  int given = 0;
  for (size_t i = 0; i < n; ++i) {
    share[i] *= total / sum;
    count[i] = std::max(1, static_cast<int>(std::floor(share[i])));
    given += count[i];
  }
  while (given < total) {  // hand out the rest by largest remainder
    size_t best = 0;
    for (size_t i = 1; i < n; ++i)
      if (share[i] - count[i] > share[best] - count[best]) best = i;
    ++count[best];
    ++given;
  }
  while (given > total) {  // the minimum of one per ring overshot: take from the fullest ring
    size_t best = 0;
    for (size_t i = 1; i < n; ++i)
      if (count[i] > count[best]) best = i;
    --count[best];
    --given;
  }
  return count;
}

}  // namespace

void PlanOptions::check() const {
  if (!target.allFinite()) throw InputError("plan: target: not finite");
  if (!std::isfinite(radius_m)) throw InputError("plan: radius_m: not finite");
  if (elevations_deg.empty()) throw InputError("plan: elevations_deg: at least one ring is needed");
  for (double e : elevations_deg) {
    if (!std::isfinite(e) || e < -90 || e > 90)
      throw InputError("plan: elevations_deg: " + std::to_string(e) + " is outside [-90, 90]");
    if (hemisphere && e < 0)
      throw InputError("plan: elevations_deg: " + std::to_string(e) +
                       " is below the table (use a full sphere to allow negative elevations)");
  }
  const int rings = static_cast<int>(elevations_deg.size()) + (top_view ? 1 : 0);
  if (views < rings)
    throw InputError("plan: views: " + std::to_string(views) + " is fewer than the " + std::to_string(rings) +
                     " rings (one view per ring at least)");
  if (width < 8 || height < 8 || width > 16384 || height > 16384)
    throw InputError("plan: image size " + std::to_string(width) + "x" + std::to_string(height) +
                     " is outside 8..16384");
  if (!(vertical_fov_deg > 1 && vertical_fov_deg < 170))
    throw InputError("plan: vertical_fov_deg: must be in (1, 170)");
}

Intrinsics plan_intrinsics(const PlanOptions& o) {
  Intrinsics k;
  k.width = o.width;
  k.height = o.height;
  k.fy = 0.5 * o.height / std::tan(0.5 * o.vertical_fov_deg * kDeg);
  k.fx = k.fy;
  k.cx = 0.5 * o.width;
  k.cy = 0.5 * o.height;
  return k;
}

Eigen::Matrix4d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  Eigen::Vector3d back = eye - target;  // OpenGL camera +z points away from what it looks at
  if (back.norm() < 1e-12) throw NumericalError("look_at: eye and target coincide");
  back.normalize();
  Eigen::Vector3d up_hint = up.normalized();
  if (std::abs(back.dot(up_hint)) > 1.0 - 1e-9) up_hint = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d right = up_hint.cross(back).normalized();
  const Eigen::Vector3d cam_up = back.cross(right);
  Eigen::Matrix4d c2w = Eigen::Matrix4d::Identity();
  c2w.block<3, 1>(0, 0) = right;
  c2w.block<3, 1>(0, 1) = cam_up;
  c2w.block<3, 1>(0, 2) = back;
  c2w.block<3, 1>(0, 3) = eye;
  return c2w;
}

double fit_radius(double bounding_radius_m, const PlanOptions& o, double fill) {
  const Intrinsics k = plan_intrinsics(o);
  // Half-angle subtended by `fill` of the smaller image side.
  const double half_side_px = 0.5 * fill * std::min(k.width, k.height);
  const double half_angle = std::atan(half_side_px / k.fy);
  return bounding_radius_m / std::sin(half_angle);
}

Plan make_plan(const PlanOptions& o) {
  o.check();
  if (!(o.radius_m > 0)) throw InputError("plan: radius_m: must be positive (or resolved from an object)");
  Plan plan;
  plan.options = o;
  plan.intrinsics = plan_intrinsics(o);
  const int ring_views = o.views - (o.top_view ? 1 : 0);
  const auto counts = views_per_ring(o.elevations_deg, ring_views);
  int index = 0;
  auto name_of = [](int i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "frame_%04d", i);
    return std::string(buf);
  };
  for (size_t r = 0; r < counts.size(); ++r) {
    const double el = o.elevations_deg[r] * kDeg;
    // Stagger rings by half a step of the ring below (golden-angle offsets would also do).
    const double step = 2 * std::numbers::pi / counts[r];
    const double stagger = (r % 2 == 1) ? 0.5 * step : 0.0;
    for (int k = 0; k < counts[r]; ++k) {
      PlannedView v;
      v.name = name_of(index++);
      v.ring = static_cast<int>(r);
      v.elevation_rad = el;
      v.azimuth_rad = o.azimuth_offset_deg * kDeg + stagger + k * step;
      const Eigen::Vector3d dir(std::cos(el) * std::cos(v.azimuth_rad), std::cos(el) * std::sin(v.azimuth_rad),
                                std::sin(el));
      v.c2w_gl = look_at(o.target + o.radius_m * dir, o.target);
      plan.views.push_back(v);
    }
  }
  if (o.top_view) {
    PlannedView v;
    v.name = name_of(index++);
    v.ring = -1;
    v.elevation_rad = std::numbers::pi / 2;
    v.c2w_gl = look_at(o.target + o.radius_m * Eigen::Vector3d::UnitZ(), o.target);
    plan.views.push_back(v);
  }
  return plan;
}

void write_plan(const Plan& plan, const std::filesystem::path& path) {
  const auto& o = plan.options;
  Json j;
  j["format"] = "pong-plan";
  j["version"] = 1;
  j["target"] = to_json_vector(o.target);
  j["radius_m"] = o.radius_m;
  j["elevations_deg"] = o.elevations_deg;
  j["hemisphere"] = o.hemisphere;
  j["camera"] = {{"w", plan.intrinsics.width}, {"h", plan.intrinsics.height}, {"fl_x", plan.intrinsics.fx},
                 {"fl_y", plan.intrinsics.fy}, {"cx", plan.intrinsics.cx}, {"cy", plan.intrinsics.cy}};
  Json views = Json::array();
  for (const auto& v : plan.views)
    views.push_back({{"name", v.name},
                     {"ring", v.ring},
                     {"elevation_rad", v.elevation_rad},
                     {"azimuth_rad", v.azimuth_rad},
                     {"transform_matrix", to_json(v.c2w_gl)}});
  j["views"] = std::move(views);
  write_json_atomic(path, j);
}

Plan read_plan(const std::filesystem::path& path) {
  auto r = JsonReader::from_file(path);
  if (r.string_or("format", "") != "pong-plan") r.fail("format: not a pong-plan file");
  Plan plan;
  auto& o = plan.options;
  o.target = r.at("target").vector(3);
  o.radius_m = r.at("radius_m").number();
  auto cam = r.at("camera");
  Intrinsics& k = plan.intrinsics;
  k.width = static_cast<int>(cam.at("w").integer());
  k.height = static_cast<int>(cam.at("h").integer());
  k.fx = cam.at("fl_x").number();
  k.fy = cam.at("fl_y").number();
  k.cx = cam.at("cx").number();
  k.cy = cam.at("cy").number();
  if (k.width <= 0 || k.height <= 0) cam.fail("image size must be positive");
  if (k.fx <= 0 || k.fy <= 0) cam.fail("focal lengths must be positive");
  o.width = k.width;
  o.height = k.height;
  o.vertical_fov_deg = 2 * std::atan(0.5 * k.height / k.fy) / kDeg;
  for (const auto& item : r.at("views").items()) {
    PlannedView v;
    v.name = item.at("name").string();
    v.ring = static_cast<int>(item.at("ring").integer());
    v.elevation_rad = item.number_or("elevation_rad", 0);
    v.azimuth_rad = item.number_or("azimuth_rad", 0);
    v.c2w_gl = item.at("transform_matrix").matrix(4, 4);
    const Eigen::Matrix3d R = v.c2w_gl.block<3, 3>(0, 0);
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0)
      item.at("transform_matrix").fail("not a rigid transform");
    plan.views.push_back(v);
  }
  if (plan.views.empty()) r.at("views").fail("no views");
  o.views = static_cast<int>(plan.views.size());
  return plan;
}

}  // namespace pong::capture
