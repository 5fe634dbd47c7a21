// The builtin objects: procedural analogues of the PONG paper's five simulation objects (camera,
// teacup, Rubik's cube, tape dispenser, teddy bear) and four simple test shapes, as CSG signed-distance
// models (sdf.h). Dimensions are in metres and follow the real objects:
//   camera          compact mirrorless camera with a standard zoom: ~11 x 7 x 6.5 cm, ~0.5 kg
//   teacup          porcelain teacup: 8 cm rim diameter, 6.5 cm tall, 3 mm walls, ~0.15-0.25 kg
//   rubiks_cube     the classic 3x3x3 cube: 5.7 cm, ~90 g
//   tape_dispenser  weighted desk dispenser (e.g. Scotch C-38 class): ~15 x 6 x 8 cm, ~0.5-0.8 kg
//   teddy_bear      a small plush bear: 15 cm tall, ~0.1 kg
// Effective densities (mass / enclosed volume) are chosen so the masses match such objects; each
// model documents its own.
#include "datasets/builtin.h"

#include <cmath>

#include "datasets/core/error.h"

namespace pong::datasets {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3f;
using namespace sdf;

Vector3d V(double x, double y, double z) { return Vector3d(x, y, z); }

// Rotation taking the z axis to the y axis (for cylinders and tori whose axis should be y).
Eigen::Matrix3d z_to_y() { return Eigen::AngleAxisd(-M_PI / 2, Vector3d::UnitX()).toRotationMatrix(); }

PartStyle style(std::string name, Vector3f color, float noise = 0.35f) {
  PartStyle s;
  s.name = std::move(name);
  s.color = color;
  s.noise_amplitude = noise;
  return s;
}
PartStyle speckled(PartStyle s, float density, float darkness) {
  s.speckle_density = density;
  s.speckle_darkness = darkness;
  return s;
}
PartStyle striped(PartStyle s, double period, Vector3d axis, float amplitude) {
  s.stripe_period_m = period;
  s.stripe_axis = axis;
  s.stripe_amplitude = amplitude;
  return s;
}

// A plate whose top edge (+z) is serrated along y: triangular teeth of `period` and `height` (the
// tape dispenser's blade). The tooth half-space is divided by its gradient norm to keep the bound.
class Serration final : public SdfNode {
 public:
  Serration(double z_top, double period, double height, int part)
      : z_top_(z_top), period_(period), height_(height), part_(part),
        norm_(std::sqrt(1.0 + std::pow(2.0 * height / period, 2))) {}
  SdfSample eval(const Vector3d& p) const override {
    const double f = p.y() / period_ - std::floor(p.y() / period_);  // [0, 1)
    const double tri = std::abs(f - 0.5) * 2.0;                       // 1 at tooth tips, 0 in valleys
    const double top = z_top_ - height_ * (1.0 - tri);
    return {(p.z() - top) / norm_, part_};
  }
  Eigen::AlignedBox3d bounds() const override {
    return Eigen::AlignedBox3d(Vector3d::Constant(-1e3), V(1e3, 1e3, z_top_));
  }

 private:
  double z_top_, period_, height_;
  int part_;
  double norm_;
};

BuiltinModel camera() {
  enum { kBody, kTop, kBarrel, kRing, kGlass, kButton, kDial, kGrip };
  BuiltinModel m;
  m.description = "compact camera: bevelled body, lens barrel with a red ring, shutter button, dial, viewfinder hump";
  const double bx = 0.055, by = 0.018, bz = 0.028, bevel = 0.005;
  const Vector3d lens(-0.008, 0.0, -0.002);  // lens axis (x, z); the barrel points to -y
  Sdf body = rounded_box(V(bx, by, bz), bevel, kBody).painted([](const Vector3d& p, int part) {
    return p.z() > 0.016 ? int(kTop) : part;
  });
  Sdf grip = rounded_box(V(0.013, 0.009, 0.025), 0.006, kGrip).translated(V(0.039, -0.019, -0.001));
  Sdf hump = rounded_box(V(0.016, 0.013, 0.0085), 0.003, kTop).translated(V(-0.008, 0.002, 0.0285));
  Sdf mount = cylinder(0.030, 0.0025, kTop).rotated(z_to_y()).translated(V(lens.x(), -by - 0.001, lens.z()));
  const double barrel_half = 0.016, front = -by - 2 * barrel_half;  // front face at y = -0.050
  Sdf barrel = rounded_cylinder(0.027, barrel_half, 0.0015, kBarrel)
                   .rotated(z_to_y())
                   .translated(V(lens.x(), -by - barrel_half, lens.z()));
  Sdf ring = torus(0.027, 0.0018, kRing).rotated(z_to_y()).translated(V(lens.x(), -0.041, lens.z()));
  Sdf recess = cylinder(0.019, 0.004, kGlass).rotated(z_to_y()).translated(V(lens.x(), front, lens.z()));
  Sdf glass = intersect(sphere(0.03, kGlass).translated(V(lens.x(), front + 0.0035 + 0.03, lens.z())),
                        cylinder(0.0185, 0.02, kGlass).rotated(z_to_y()).translated(V(lens.x(), front, lens.z())));
  Sdf button = rounded_cylinder(0.0045, 0.002, 0.0007, kButton).translated(V(0.039, -0.017, bz + 0.001));
  Sdf collar = cylinder(0.0065, 0.001, kTop).translated(V(0.039, -0.017, bz + 0.0));
  Sdf dial = rounded_cylinder(0.0095, 0.003, 0.0008, kDial).translated(V(0.022, 0.004, bz + 0.0015));
  Sdf cam = smooth_unite(body, grip, 0.004);
  cam = smooth_unite(cam, hump, 0.003);
  cam = unite({cam, mount, barrel, ring});
  cam = unite(subtract(cam, recess), glass);
  cam = unite({cam, smooth_unite(button, collar, 0.001), dial});
  m.sdf = cam;
  m.parts = {speckled(style("leatherette body", {0.11f, 0.11f, 0.115f}, 0.8f), 0.35f, 0.6f),
             striped(style("silver top plate", {0.62f, 0.62f, 0.64f}, 0.3f), 0.003, V(1, 0, 0), 0.15f),
             striped(style("lens barrel", {0.08f, 0.08f, 0.08f}, 0.6f), 0.002, V(0, 1, 0), 0.5f),
             style("red lens ring", {0.72f, 0.06f, 0.04f}, 0.3f),
             speckled(style("lens glass", {0.03f, 0.06f, 0.16f}, 0.4f), 0.2f, 0.5f),
             style("chrome shutter button", {0.85f, 0.85f, 0.85f}, 0.2f),
             striped(style("mode dial", {0.45f, 0.46f, 0.5f}, 0.3f), 0.0015, V(1, 1, 0), 0.4f),
             speckled(style("brown leather grip", {0.28f, 0.13f, 0.06f}, 0.6f), 0.3f, 0.5f)};
  // A compact camera with a kit lens weighs about 0.45-0.6 kg for about 0.45 l of envelope.
  m.density_kg_m3 = 1450.0;
  m.density_note = "compact camera with lens: ~0.45 kg over its enclosed volume";
  m.default_resolution = 190;
  m.parameters = {{"body_m", {2 * bx, 2 * by, 2 * bz}}, {"bevel_m", bevel}, {"lens_radius_m", 0.027},
                  {"lens_length_m", 2 * barrel_half}, {"ring_tube_radius_m", 0.0018}};
  return m;
}

BuiltinModel teacup() {
  enum { kGlaze, kBand, kGold, kFoot, kInside };
  BuiltinModel m;
  m.description = "porcelain teacup: 3 mm walls, open top with a rounded rim, foot ring, torus-segment handle";
  const double z0 = 0.004, top = 0.0635, wall = 0.003, r_bottom = 0.027, r_rim = 0.0397;
  const double slope = (r_rim - r_bottom) / (top - z0);
  const double z_tall = 0.075;  // the cone continues above the rim so the cavity opens the top
  const double half = 0.5 * (z_tall - z0);
  Sdf outer = capped_cone(half, r_bottom, r_bottom + slope * (z_tall - z0), kGlaze).translated(V(0, 0, z0 + half));
  Sdf cavity = outer.inflated(-wall).with_part(kInside);
  Sdf body = intersect(subtract(outer, cavity), halfspace(V(0, 0, 1), top, kGlaze));
  const double r_mid = r_bottom + slope * (top - z0) - 0.5 * wall / std::cos(std::atan(slope));
  Sdf rim = torus(r_mid, 0.5 * wall + 0.0001, kGold).translated(V(0, 0, top));
  Sdf foot = subtract(cylinder(0.024, 0.0025, kFoot).translated(V(0, 0, 0.0025)),
                      cylinder(0.0205, 0.0025, kFoot).translated(V(0, 0, 0.0)));
  Sdf handle = torus(0.0165, 0.0042, kGold).rotated(z_to_y()).translated(V(0.0445, 0, 0.036));
  handle = subtract(intersect(handle, halfspace(V(-1, 0, 0), -0.026, kGold)), cavity.inflated(0.0008));
  Sdf cup = smooth_unite(body, rim, 0.001);
  cup = smooth_unite(cup, foot, 0.0015);
  cup = smooth_unite(cup, handle, 0.003);
  m.sdf = cup.painted([](const Vector3d& p, int part) {
    return part == kGlaze && p.z() > 0.050 && p.z() < 0.057 ? int(kBand) : part;
  });
  m.parts = {speckled(style("cream glaze", {0.86f, 0.82f, 0.72f}, 0.25f), 0.15f, 0.25f),
             striped(style("blue band", {0.08f, 0.18f, 0.6f}, 0.3f), 0.004, V(1, 1, 0), 0.4f),
             style("gold rim and handle", {0.78f, 0.56f, 0.16f}, 0.35f),
             speckled(style("unglazed foot", {0.66f, 0.56f, 0.42f}, 0.5f), 0.4f, 0.35f),
             speckled(style("white inside", {0.9f, 0.9f, 0.87f}, 0.2f), 0.2f, 0.3f)};
  m.density_kg_m3 = 2400.0;
  m.density_note = "porcelain (2300-2500 kg/m^3), solid walls";
  m.default_resolution = 180;
  m.parameters = {{"rim_diameter_m", 2 * r_rim},   {"bottom_radius_m", r_bottom}, {"height_m", top + 0.0015},
                  {"wall_thickness_m", wall},        {"handle_major_radius_m", 0.0165},
                  {"handle_tube_radius_m", 0.0042}, {"foot_ring_radius_m", 0.024}};
  return m;
}

BuiltinModel rubiks_cube() {
  enum { kPlastic, kWhite, kYellow, kRed, kOrange, kBlue, kGreen };
  BuiltinModel m;
  m.description = "3x3x3 puzzle cube: 27 bevelled cubies with grooves, six sticker colours";
  const double pitch = 0.0192, half = 0.0092, bevel = 0.0016, extent = pitch + half;
  std::vector<Sdf> cubies;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j)
      for (int k = -1; k <= 1; ++k)
        cubies.push_back(rounded_box(V(half, half, half), bevel, kPlastic).translated(pitch * V(i, j, k)));
  cubies.push_back(rounded_box(Vector3d::Constant(extent - 0.0012), 0.003, kPlastic));
  m.sdf = unite(cubies).painted([=](const Vector3d& p, int part) {
    int axis;
    const double a = p.cwiseAbs().maxCoeff(&axis);
    if (a < extent - 0.0008) return part;  // not on an outer face
    // Sticker: inset from each cubie's edges in the two other axes.
    for (int t = 0; t < 3; ++t) {
      if (t == axis) continue;
      const double local = p[t] - pitch * std::round(p[t] / pitch);
      if (std::abs(local) > half - bevel - 0.0006) return part;
    }
    static const int colour[3][2] = {{kOrange, kRed}, {kGreen, kBlue}, {kYellow, kWhite}};  // [axis][positive]
    return colour[axis][p[axis] > 0];
  });
  m.parts = {speckled(style("black plastic", {0.05f, 0.05f, 0.055f}, 0.6f), 0.3f, 0.5f),
             speckled(style("white", {0.88f, 0.88f, 0.86f}, 0.25f), 0.15f, 0.3f),
             speckled(style("yellow", {0.9f, 0.75f, 0.04f}, 0.25f), 0.15f, 0.3f),
             speckled(style("red", {0.72f, 0.04f, 0.05f}, 0.25f), 0.15f, 0.3f),
             speckled(style("orange", {0.92f, 0.33f, 0.02f}, 0.25f), 0.15f, 0.3f),
             speckled(style("blue", {0.03f, 0.14f, 0.62f}, 0.25f), 0.15f, 0.3f),
             speckled(style("green", {0.03f, 0.5f, 0.13f}, 0.25f), 0.15f, 0.3f)};
  // A 57 mm cube weighs 80-100 g: hollow ABS cubies around a core, ~0.5 g/cm^3 effective.
  m.density_kg_m3 = 480.0;
  m.density_note = "hollow ABS puzzle cube: ~90 g for 5.7 cm";
  m.default_resolution = 135;
  m.parameters = {{"side_m", 2 * extent}, {"cubie_pitch_m", pitch}, {"cubie_side_m", 2 * half},
                  {"bevel_radius_m", bevel}, {"groove_depth_m", 0.0012}};
  return m;
}

BuiltinModel tape_dispenser() {
  enum { kBase, kHub, kTape, kCore, kBlade };
  BuiltinModel m;
  m.description = "desk tape dispenser: weighted base with a curved cradle, tape roll on a hub, serrated blade";
  const Vector3d axis(-0.025, 0.0, 0.047);  // roll axis (along y)
  Sdf base = rounded_box(V(0.075, 0.03, 0.011), 0.005, kBase).translated(V(0, 0, 0.011));
  Sdf cradle = cylinder(0.036, 0.0205, kBase).rotated(z_to_y()).translated(axis);
  base = smooth_subtract(base, cradle, 0.003);
  std::vector<Sdf> cheeks;
  for (double s : {-1.0, 1.0}) {
    Sdf disc = rounded_cylinder(0.022, 0.0045, 0.0015, kBase).rotated(z_to_y()).translated(axis + V(0, s * 0.0245, 0));
    Sdf post = rounded_box(V(0.024, 0.0045, 0.014), 0.002, kBase).translated(V(axis.x(), s * 0.0245, 0.030));
    cheeks.push_back(smooth_unite(disc, post, 0.006));
  }
  Sdf frame = smooth_unite(smooth_unite(base, cheeks[0], 0.004), cheeks[1], 0.004);
  Sdf arm = rounded_box(V(0.012, 0.026, 0.015), 0.004, kBase).translated(V(0.060, 0, 0.030));
  frame = smooth_unite(frame, arm, 0.005);
  Sdf hub = cylinder(0.0125, 0.024, kHub).rotated(z_to_y()).translated(axis);
  Sdf roll = subtract(rounded_cylinder(0.032, 0.0095, 0.0008, kTape), cylinder(0.0122, 0.012, kTape))
                 .rotated(z_to_y())
                 .translated(axis)
                 .painted([=](const Vector3d& p, int part) {
                   return std::hypot(p.x() - axis.x(), p.z() - axis.z()) < 0.0165 ? int(kCore) : part;
                 });
  Sdf plate = box(V(0.001, 0.0125, 0.0075), kBlade).translated(V(0.0725, 0, 0.043));
  Sdf blade = intersect(plate, Sdf(std::make_shared<const Serration>(0.0505, 0.0022, 0.0015, kBlade)));
  m.sdf = unite({frame, hub, roll, blade});
  m.parts = {speckled(style("black weighted base", {0.14f, 0.14f, 0.15f}, 0.7f), 0.3f, 0.5f),
             style("grey hub", {0.5f, 0.5f, 0.52f}, 0.35f),
             striped(style("amber tape", {0.78f, 0.6f, 0.28f}, 0.3f), 0.0025, V(1, 0, 1), 0.25f),
             speckled(style("cardboard core", {0.46f, 0.31f, 0.15f}, 0.5f), 0.4f, 0.35f),
             striped(style("steel blade", {0.7f, 0.7f, 0.72f}, 0.3f), 0.0022, V(0, 1, 0), 0.3f)};
  // Weighted dispensers (sand- or metal-filled base) weigh 0.5-0.8 kg.
  m.density_kg_m3 = 1700.0;
  m.density_note = "weighted dispenser (filled base): ~0.6 kg";
  m.default_resolution = 230;
  m.parameters = {{"base_m", {0.15, 0.06, 0.022}}, {"roll_outer_radius_m", 0.032}, {"roll_inner_radius_m", 0.0122},
                  {"tape_width_m", 0.019},         {"hub_radius_m", 0.0125},       {"blade_tooth_pitch_m", 0.0022},
                  {"blade_tooth_height_m", 0.0015}};
  return m;
}

BuiltinModel teddy_bear() {
  enum { kFur, kMuzzle, kNose, kEyes, kPads, kRibbon };
  BuiltinModel m;
  m.description = "sitting plush teddy bear: smooth union of ellipsoids (body, head, snout, ears, arms, legs)";
  auto tilt = [](Sdf s, double about_y, double about_x) {
    return s.rotated(about_y, Vector3d::UnitY()).rotated(about_x, Vector3d::UnitX());
  };
  const double k = 0.008;
  Sdf bear = smooth_unite(ellipsoid(V(0.036, 0.031, 0.042), kFur).translated(V(0, 0, 0.047)),
                          ellipsoid(V(0.031, 0.028, 0.029), kFur).translated(V(0, -0.004, 0.107)), k);
  for (double s : {-1.0, 1.0}) {
    bear = smooth_unite(bear, ellipsoid(V(0.011, 0.0055, 0.0105), kFur).translated(V(s * 0.024, 0.0, 0.132)), 0.005);
    bear = smooth_unite(bear, tilt(ellipsoid(V(0.011, 0.012, 0.027), kFur), s * 0.45, 0.5).translated(V(s * 0.037, -0.012, 0.058)), k);
    bear = smooth_unite(bear, ellipsoid(V(0.014, 0.027, 0.013), kFur).translated(V(s * 0.02, -0.028, 0.014)), k);
    bear = smooth_unite(bear, ellipsoid(V(0.011, 0.004, 0.011), kPads).translated(V(s * 0.02, -0.0535, 0.015)), 0.002);
    bear = smooth_unite(bear, sphere(0.0035, kEyes).translated(V(s * 0.012, -0.0265, 0.115)), 0.001);
  }
  bear = smooth_unite(bear, ellipsoid(V(0.014, 0.012, 0.010), kMuzzle).translated(V(0, -0.029, 0.099)), 0.005);
  bear = smooth_unite(bear, ellipsoid(V(0.006, 0.004, 0.004), kNose).translated(V(0, -0.0395, 0.104)), 0.0015);
  bear = smooth_unite(bear, torus(0.023, 0.003, kRibbon).translated(V(0, -0.002, 0.081)), 0.002);
  bear = intersect(bear, halfspace(V(0, 0, -1), -0.003, kFur));  // flat seat
  const double scale = 0.15 / (0.1425 - 0.003);                 // 15 cm tall
  m.sdf = bear.scaled(scale);
  m.parts = {speckled(style("brown fur", {0.42f, 0.26f, 0.11f}, 0.8f), 0.4f, 0.45f),
             speckled(style("tan muzzle", {0.78f, 0.62f, 0.42f}, 0.4f), 0.3f, 0.3f),
             style("black nose", {0.03f, 0.02f, 0.02f}, 0.4f),
             style("black eyes", {0.02f, 0.02f, 0.03f}, 0.3f),
             speckled(style("paw pads", {0.86f, 0.72f, 0.56f}, 0.4f), 0.2f, 0.3f),
             striped(style("red ribbon", {0.72f, 0.04f, 0.08f}, 0.3f), 0.003, V(0, 0, 1), 0.3f)};
  // Plush and polyester fibre fill: a 15 cm bear weighs ~0.1 kg.
  m.density_kg_m3 = 150.0;
  m.density_note = "plush with fibre fill: ~0.1 kg for 15 cm";
  m.default_resolution = 215;
  m.parameters = {{"height_m", 0.15}, {"smooth_union_radius_m", k * scale}, {"scale", scale}};
  return m;
}

BuiltinModel simple(const std::string& name) {
  BuiltinModel m;
  PartStyle s;
  if (name == "sphere") {
    m.description = "test shape: sphere, radius 0.05 m";
    m.sdf = sphere(0.05);
    s = striped(style("orange", {0.85f, 0.36f, 0.08f}, 0.5f), 0.01, V(0, 0, 1), 0.3f);
    m.parameters = {{"radius_m", 0.05}};
    m.default_resolution = 170;
  } else if (name == "box") {
    m.description = "test shape: box 0.06 x 0.04 x 0.08 m, sharp edges";
    m.sdf = box(V(0.03, 0.02, 0.04));
    s = style("blue", {0.1f, 0.25f, 0.7f}, 0.5f);
    m.parameters = {{"size_m", {0.06, 0.04, 0.08}}};
    m.default_resolution = 200;
  } else if (name == "rounded_box") {
    m.description = "test shape: box 0.06 x 0.04 x 0.08 m with 8 mm rounded edges";
    m.sdf = rounded_box(V(0.03, 0.02, 0.04), 0.008);
    s = style("green", {0.12f, 0.55f, 0.2f}, 0.5f);
    m.parameters = {{"size_m", {0.06, 0.04, 0.08}}, {"edge_radius_m", 0.008}};
    m.default_resolution = 200;
  } else {
    m.description = "test shape: cylinder, radius 0.03 m, height 0.08 m, axis z";
    m.sdf = cylinder(0.03, 0.04);
    s = style("red", {0.75f, 0.1f, 0.08f}, 0.5f);
    m.parameters = {{"radius_m", 0.03}, {"height_m", 0.08}};
    m.default_resolution = 190;
  }
  m.parts = {speckled(s, 0.25f, 0.4f)};
  m.density_kg_m3 = 1000.0;
  m.density_note = "test shape: water density";
  return m;
}

const std::vector<std::string>& names() {
  static const std::vector<std::string> n = {"camera", "teacup",      "rubiks_cube", "tape_dispenser", "teddy_bear",
                                             "sphere", "box",         "rounded_box", "cylinder"};
  return n;
}

}  // namespace

std::vector<std::string> builtin_object_names() { return names(); }

bool is_test_shape(const std::string& name) {
  return name == "sphere" || name == "box" || name == "rounded_box" || name == "cylinder";
}

BuiltinModel builtin_model(const std::string& name) {
  BuiltinModel m;
  if (name == "camera") m = camera();
  else if (name == "teacup") m = teacup();
  else if (name == "rubiks_cube") m = rubiks_cube();
  else if (name == "tape_dispenser") m = tape_dispenser();
  else if (name == "teddy_bear") m = teddy_bear();
  else if (is_test_shape(name)) m = simple(name);
  else {
    std::string list;
    for (const auto& n : names()) list += (list.empty() ? "" : ", ") + n;
    throw InputError("unknown builtin object '" + name + "' (builtin objects: " + list + ")");
  }
  m.name = name;
  return m;
}

std::string builtin_object_description(const std::string& name) { return builtin_model(name).description; }

}  // namespace pong::datasets
