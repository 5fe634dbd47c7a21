// Filling a density's enclosed voids (surface/enclosed_voids.h): a hollow shell, a shell with a
// pinhole (joined to the outside through an opening narrower than the ball), a cup whose mouth is
// wider than the ball (kept open), and bad inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "datasets/core/error.h"
#include "surface/enclosed_voids.h"
#include "datasets/object.h"
#include "surface/marching_cubes.h"
#include "tests/surface/occupancy_grid.h"

using namespace pong;
using namespace pong::surface;
using Eigen::Vector3d;

namespace {

using test_grids::occupancy;

// A spherical shell 0.03 < |x| < 0.04 (wall 4 voxels at 2.5 mm), optionally with a cylindrical hole
// of radius `hole` along +z through the wall.
ScalarGrid shell(double hole) {
  return occupancy(41, [&](const Vector3d& x) {
    const double r = x.norm();
    if (hole > 0 && x.z() > 0 && std::hypot(x.x(), x.y()) < hole) return false;
    return r > 0.03 && r < 0.04;
  });
}

double inside_value(const ScalarGrid& g) { return g.values[g.index(20, 20, 20)]; }  // the centre

}  // namespace

TEST(EnclosedVoids, FillsAHollowShellAndLeavesTheOutsideAlone) {
  ScalarGrid g = shell(0);
  const ScalarGrid before = g;
  const VoidFilling st = fill_enclosed_voids(g, 0.5, 0);
  EXPECT_EQ(inside_value(g), 1.0);  // the cavity is solid now
  EXPECT_EQ(st.fill_value, 1.0);
  // Exactly the cavity's points: |x| <= 0.03 (4/3 pi 12^3 voxels, about 7238 points).
  int64_t cavity = 0;
  for (int64_t i = 0; i < g.num_points(); ++i) {
    const double r = g.position(int(i / (41 * 41)), int(i / 41 % 41), int(i % 41)).norm();
    const bool in_cavity = before.values[i] == 0 && r <= 0.03 + 1e-12;
    cavity += in_cavity;
    if (!in_cavity) {
      EXPECT_EQ(g.values[i], before.values[i]) << i;
    }
  }
  EXPECT_EQ(st.filled_points, cavity);
  EXPECT_NEAR(double(cavity), 4.0 / 3 * M_PI * 12 * 12 * 12, 400);
  // The mesh of the filled grid is one surface (the outer sphere), not two.
  MeshStats ms;
  MeshOptions mo;
  mo.largest_component = false;
  extract_mesh(before, 0.5, true, mo, nullptr, &ms);
  EXPECT_EQ(ms.components, 2);
  extract_mesh(g, 0.5, true, mo, nullptr, &ms);
  EXPECT_EQ(ms.components, 1);
}

TEST(EnclosedVoids, ClosesOpeningsNarrowerThanTheBallOnly) {
  // A 3.5 mm hole (1.4 voxels radius): flood fill alone goes through it, a 2-voxel ball does not.
  ScalarGrid g = shell(0.0035);
  fill_enclosed_voids(g, 0.5, 0);
  EXPECT_EQ(inside_value(g), 0.0);
  g = shell(0.0035);
  const VoidFilling st = fill_enclosed_voids(g, 0.5, 2);
  EXPECT_EQ(inside_value(g), 1.0);
  EXPECT_GT(st.filled_points, 7000);
  // A wide mouth (15 mm, 6 voxels) stays open with the same ball: a cup is not filled.
  g = shell(0.015);
  fill_enclosed_voids(g, 0.5, 2);
  EXPECT_EQ(inside_value(g), 0.0);
  // Points next to the outer surface outside stay empty (the opening of empty space is exact on
  // convex parts): the value just outside the outer sphere is unchanged.
  EXPECT_EQ(g.values[g.index(20, 20, 37)], 0.0);  // (0, 0, 0.0425): in the mouth
  EXPECT_EQ(g.values[g.index(37, 20, 20)], 0.0);  // (0.0425, 0, 0)
}

TEST(EnclosedVoids, BadInputsAreClearErrors) {
  ScalarGrid g = shell(0);
  EXPECT_THROW(fill_enclosed_voids(g, 0.5, -1), InputError);
  ScalarGrid bad = g;
  bad.values[5] = NAN;
  EXPECT_THROW(fill_enclosed_voids(bad, 0.5, 1), InputError);
  ScalarGrid empty;
  EXPECT_THROW(fill_enclosed_voids(empty, 0.5, 1), InputError);
  // Nothing solid (level above every value): nothing is filled, no error.
  ScalarGrid all_empty = g;
  const VoidFilling st = fill_enclosed_voids(all_empty, 2.0, 1);
  EXPECT_EQ(st.filled_points, 0);
  EXPECT_EQ(all_empty.values, g.values);
}

// Guided cavity filling (fill_cavities_guided). The shells are smoothed by the extraction's default
// 1.5 voxels first and meshed at a low level (0.1 of the solid's 1), as a fit's silhouette level is
// low against its solid values; that is where a 2.5-voxel guide closes holes a few voxels wide.
namespace {

constexpr double kLow = 0.1;

ScalarGrid smoothed_shell(double hole) { return gaussian_smoothed(shell(hole), 1.5 * 0.0025); }

CavityFillOptions guide(double sigma_voxels, int margin, int table_margin = 2) {
  CavityFillOptions o;
  o.enabled = true;
  o.table_margin_voxels = table_margin;
  o.guide_sigma_voxels = sigma_voxels;
  o.margin_voxels = margin;
  return o;
}

int components(const ScalarGrid& g, double level) {
  MeshStats ms;
  MeshOptions mo;
  mo.largest_component = false;
  extract_mesh(g, level, true, mo, nullptr, &ms);
  return ms.components;
}

}  // namespace

TEST(GuidedCavities, FillsACavityBehindAHoleTheOpeningLeavesOpen) {
  // A 10 mm hole (4 voxels radius): at the default smoothing it stays open at the low level, flood
  // fill alone does not close it; the 2.5-voxel guide does.
  ScalarGrid g = smoothed_shell(0.010);
  const ScalarGrid before = g;
  ASSERT_LE(inside_value(g), kLow);
  EXPECT_EQ(components(before, kLow), 1);  // outer and inner sheets joined through the hole
  ScalarGrid v = before;
  EXPECT_EQ(fill_enclosed_voids(v, kLow, 0).filled_points, 0);
  const CavityFilling st = fill_cavities_guided(g, kLow, 1.5 * 0.0025, guide(2.5, 2));
  EXPECT_GT(inside_value(g), kLow);  // the centre is solid now
  EXPECT_NEAR(st.guide_extra_sigma_m, 2.0 * 0.0025, 1e-12);  // sqrt(2.5^2 - 1.5^2) voxels
  EXPECT_GT(st.guide_outside_points, 0);
  // The cavity (|x| < ~0.027 at this level) is about 4/3 pi 10.8^3 = 5300 points; most of it is filled,
  // nothing outside the shell is touched.
  EXPECT_GT(st.filled_points, 3500);
  EXPECT_LT(st.filled_points, 7500);
  for (int64_t i = 0; i < g.num_points(); ++i) {
    const double r = g.position(int(i / (41 * 41)), int(i / 41 % 41), int(i % 41)).norm();
    if (r > 0.04) {  // outside the shell (the hole's channel is capped: filled beyond the margin)
      EXPECT_EQ(g.values[i], before.values[i]) << i;
    }
  }
  // The filled cavity leaves a dent (the hole's mouth, capped 2 voxels in), not an inner sheet: the
  // level set's mesh gains most of the cavity's volume (4/3 pi 0.027^3 at this level).
  MeshOptions mo;
  const TriangleMesh after_mesh = extract_mesh(g, kLow, true, mo);
  const TriangleMesh before_mesh = extract_mesh(before, kLow, true, mo);
  const double cavity = 4.0 / 3 * M_PI * std::pow(0.027, 3);
  EXPECT_GT(datasets::mesh_volume(after_mesh), datasets::mesh_volume(before_mesh) + 0.6 * cavity);
}

TEST(GuidedCavities, KeepsACupOpenAndAConvexSolidAsItIs) {
  // A cup: the same shell with a 20 mm mouth (8 voxels radius): the guide leaves it open.
  ScalarGrid cup = smoothed_shell(0.020);
  const ScalarGrid cup_before = cup;
  const CavityFilling st = fill_cavities_guided(cup, kLow, 1.5 * 0.0025, guide(2.5, 2));
  EXPECT_LE(inside_value(cup), kLow);
  EXPECT_EQ(st.filled_points, 0);
  EXPECT_EQ(cup.values, cup_before.values);
  // A box with sharp edges (the guide rounds them inward): margin 1 keeps every value.
  ScalarGrid box = gaussian_smoothed(occupancy(41, [](const Vector3d& x) { return x.cwiseAbs().maxCoeff() < 0.03; }), 0.00375);
  const ScalarGrid box_before = box;
  EXPECT_EQ(fill_cavities_guided(box, 0.5, 0.00375, guide(3, 1)).filled_points, 0);
  EXPECT_EQ(box.values, box_before.values);
  // Off: nothing happens.
  ScalarGrid g = smoothed_shell(0.010);
  const ScalarGrid g_before = g;
  CavityFillOptions off = guide(2.5, 2);
  off.enabled = false;
  EXPECT_EQ(fill_cavities_guided(g, kLow, 0.00375, off).filled_points, 0);
  EXPECT_EQ(g.values, g_before.values);
}

TEST(GuidedCavities, MarginKeepsShallowConcavities) {
  // A box with a 5 mm wide (2 voxels), 5 mm deep slot in its top: the guide closes the slot; margin 2
  // keeps it open (every point of it is within 2 voxels of the guide's outside), margin 0 fills it.
  auto slotted = [](const Vector3d& x) {
    if (x.cwiseAbs().maxCoeff() >= 0.03) return false;
    return !(std::abs(x.x()) < 0.0025 + 1e-9 && x.z() > 0.025 - 1e-9);
  };
  const ScalarGrid base = occupancy(41, slotted);
  ScalarGrid m2 = base, m0 = base;
  const CavityFilling s2 = fill_cavities_guided(m2, 0.5, 0, guide(2.5, 2));
  const CavityFilling s0 = fill_cavities_guided(m0, 0.5, 0, guide(2.5, 0));
  EXPECT_EQ(s2.filled_points, 0);
  EXPECT_EQ(m2.values, base.values);
  EXPECT_GT(s0.filled_points, 0);
}

TEST(GuidedCavities, BadOptionsAreClearErrors) {
  ScalarGrid g = smoothed_shell(0.010);
  const ScalarGrid before = g;
  const std::vector<std::pair<CavityFillOptions, std::string>> bad_options = {
      {guide(-1, 2), "guide_sigma_voxels"}, {guide(NAN, 2), "guide_sigma_voxels"}, {guide(17, 2), "guide_sigma_voxels"},
      {guide(2.5, -1), "margin_voxels"},    {guide(2.5, 17), "margin_voxels"},     {guide(2.5, 2, -1), "table_margin_voxels"}};
  for (const auto& [o, field] : bad_options) {
    try {
      fill_cavities_guided(g, kLow, 0.00375, o);
      ADD_FAILURE() << "accepted " << o.to_json().dump();
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(g.values, before.values);  // nothing changed by a rejected call
  ScalarGrid bad = g;
  bad.values[7] = NAN;
  EXPECT_THROW(fill_cavities_guided(bad, kLow, 0.00375, guide(2.5, 2)), InputError);
  EXPECT_THROW(fill_cavities_guided(g, NAN, 0.00375, guide(2.5, 2)), InputError);
  EXPECT_THROW(fill_cavities_guided(g, kLow, 0.00375, guide(2.5, 2), NAN), InputError);
  // JSON: unknown keys and bad values name the field.
  const JsonReader j = JsonReader::from_string(R"({"guide_sigma_voxels": 2.5, "margin": 1})", "config.json");
  EXPECT_THROW(cavity_fill_from_json(j, CavityFillOptions{}), InputError);
  const JsonReader k = JsonReader::from_string(R"({"guide_sigma_voxels": -3})", "config.json");
  EXPECT_THROW(cavity_fill_from_json(k, CavityFillOptions{}), InputError);
  const CavityFillOptions ok =
      cavity_fill_from_json(JsonReader::from_string(R"({"margin_voxels": 1, "enabled": false})", "config.json"), guide(2.5, 2));
  EXPECT_EQ(ok.guide_sigma_voxels, 2.5);
  EXPECT_EQ(ok.margin_voxels, 1);
  EXPECT_FALSE(ok.enabled);
}

// The support plane closes a cavity that opens onto the table (a fit's hollow box with no bottom face:
// the Rubik's cube), also with a gap in a wall in the first voxels above the table (at this level the
// smoothing already closes that gap: the slab's own effect is not isolated here); an upright cup on
// the same table stays open.
namespace {

constexpr double kTable = -0.03;  // the box stands on z = -0.03; the grid goes on below it

// Walls 4 voxels thick around |x|, |y| < 0.02 from the table up, a lid on top; `open_top`: no lid
// (a cup) and a floor instead; `slit`: a 1-voxel gap through one wall just above the table.
ScalarGrid box_shell(bool open_top, bool slit) {
  return gaussian_smoothed(occupancy(41, [&](const Vector3d& x) {
    const double m = std::max(std::abs(x.x()), std::abs(x.y()));
    if (m >= 0.03 || x.z() < kTable || x.z() >= 0.03) return false;
    if (slit && x.x() > 0.019 && std::abs(x.y()) < 0.01 && x.z() < kTable + 0.0026) return false;
    const bool in_wall = m >= 0.02;
    return in_wall || (open_top ? x.z() < kTable + 0.01 : x.z() >= 0.02);
  }), 1.5 * 0.0025);
}

}  // namespace

TEST(GuidedCavities, TheSupportPlaneClosesACavityOpenOntoTheTable) {
  for (const bool slit : {false, true}) {
    ScalarGrid g = box_shell(false, slit);
    ScalarGrid free = g;
    // No table: the cavity opens downwards into the empty space under the table: not filled.
    EXPECT_EQ(fill_cavities_guided(free, kLow, 0.00375, guide(2.5, 2)).filled_points, 0) << slit;
    const CavityFilling st = fill_cavities_guided(g, kLow, 0.00375, guide(2.5, 2), kTable);
    ASSERT_TRUE(st.table_z_m.has_value());
    EXPECT_GT(inside_value(g), kLow) << slit;
    EXPECT_GT(g.values[g.index(20, 20, 9)], kLow) << slit;  // z = -0.0275: the slab, filled down to the table
    EXPECT_GT(st.filled_table_points, 0);
    // The cavity: 15 x 15 x 20 points, less what the smoothing adds to the walls at this low level;
    // every filled point is inside the box.
    EXPECT_GT(st.filled_points, 1500) << slit;
    EXPECT_LE(st.filled_points, 15 * 15 * 20) << slit;
    for (int64_t i = 0; i < g.num_points(); ++i) {
      const Vector3d x = g.position(int(i / (41 * 41)), int(i / 41 % 41), int(i % 41));
      if (std::max(std::abs(x.x()), std::abs(x.y())) > 0.02 || x.z() < kTable - 1e-9) {
        EXPECT_EQ(g.values[i], free.values[i]) << i;
      }
    }
  }
  // An upright cup on the table: its mouth faces up, open to the border: kept.
  ScalarGrid cup = box_shell(true, false);
  const ScalarGrid cup_before = cup;
  EXPECT_EQ(fill_cavities_guided(cup, kLow, 0.00375, guide(2.5, 2), kTable).filled_points, 0);
  EXPECT_EQ(cup.values, cup_before.values);
}

TEST(GuidedCavities, TheOpeningClosesNarrowHolesWhateverTheDensityAround) {
  // The 3.5 mm pinhole (1.4 voxels radius) in the 0/1 shell at level 0.5: open for the density itself
  // as the guide, closed by an opening of 2 voxels; the cavity is filled, the outside is not touched.
  CavityFillOptions o = guide(0, 1);
  ScalarGrid g = shell(0.0035);
  const ScalarGrid before = g;
  EXPECT_EQ(fill_cavities_guided(g, 0.5, 0, o).filled_points, 0);
  o.guide_opening_voxels = 2;
  const CavityFilling st = fill_cavities_guided(g, 0.5, 0, o);
  EXPECT_EQ(inside_value(g), 1.0);
  EXPECT_GT(st.filled_points, 5000);  // the cavity: 7238 points, less the hole's mouth capped 3 voxels in
  EXPECT_LT(st.filled_points, 7300);
  for (int64_t i = 0; i < g.num_points(); ++i) {
    if (g.position(int(i / (41 * 41)), int(i / 41 % 41), int(i % 41)).norm() > 0.04) {
      EXPECT_EQ(g.values[i], before.values[i]) << i;
    }
  }
  o.guide_opening_voxels = 17;
  EXPECT_THROW(fill_cavities_guided(g, 0.5, 0, o), InputError);
}
