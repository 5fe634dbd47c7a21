// The support plane: a synthetic capture's object rests on the table, the plane z = table_z of
// the world (= object) frame (capture/synthetic.h: z up, table at z = 0). No camera sees the
// object's underside, so the fit's density there is unconstrained (the masks' visual hull is open
// downwards: rays to the table are background in every view, but rays under the object are
// occluded by it). The solid cannot extend below the table, so the field is cut by the half-space
// z >= z0 as by another level set: f <- min(f, level + g (z - z0)) for a field that is larger
// inside, with g the field's own median gradient across its level set (level_gradient_scale), so
// the cut face is as sharp as the rest of the surface and the surface stays C2 after splining away
// from the crease.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>

#include "surface/bspline_grid.h"

namespace pong::surface {

// The table height recorded by a capture folder: synthetic.json "options": {"table": true,
// "table_z": z (optional, default 0)}; nullopt when the file is absent or there is no table.
// Throws InputError naming the file for a malformed synthetic.json.
std::optional<double> capture_support_z(const std::filesystem::path& capture_dir);

struct SupportCut {
  double z_m = 0, gradient = 0;
  int64_t changed_points = 0;      // grid points whose value was lowered
};

// Cuts `field` (larger = more solid, surface at `level`) below z = z_m in place. InputError for a
// non-finite z or a level the field does not cross.
SupportCut cut_below_support_plane(ScalarGrid& field, double level, double z_m);

// The object rests on the table, so where its solid starts just above the plane the gap between is
// the unseen underside, not air: no camera sees it, and the fit's density there is whatever its
// priors left (measured on the sim5 fits: the Rubik's cube's cut face tilts 7.5 deg (median) away
// from the table's normal in its middle, its vertices 0.16 mm below to 0.44 mm above the plane).
// fill_to_support_plane fills, in each vertical grid column whose `decide` value (the smoothed field)
// first reaches `level` no higher than `contact_height_m` above z = z_m, the `samples` below that
// point down to 3 spacings under the plane with the inside value found there (the largest `decide`
// value of that point and the two above it); columns that start higher (overhangs, a handle, a foot
// ring's hollow) are left alone. The caller re-smooths `samples` and then cuts at the plane, which
// makes the filled bottom the plane itself. Throws InputError for a non-finite z or a negative height.
struct SupportFill {
  double contact_height_m = 0;
  int64_t filled_columns = 0, filled_points = 0;
};
SupportFill fill_to_support_plane(ScalarGrid& samples, const ScalarGrid& decide, double level, double z_m,
                                  double contact_height_m);

}  // namespace pong::surface
