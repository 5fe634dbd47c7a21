#include "surface/support_plane.h"

#include <algorithm>
#include <cmath>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "surface/density_surface.h"

namespace pong::surface {

std::optional<double> capture_support_z(const std::filesystem::path& capture_dir) {
  const auto file = capture_dir / "synthetic.json";
  if (!std::filesystem::exists(file)) return std::nullopt;
  const JsonReader r = JsonReader::from_file(file);
  const auto opts = r.find("options");
  if (!opts) return std::nullopt;
  const auto table = opts->find("table");
  if (!table || !table->boolean()) return std::nullopt;
  return opts->number_or("table_z", 0.0);
}

SupportCut cut_below_support_plane(ScalarGrid& f, double level, double z_m) {
  if (!std::isfinite(z_m)) throw InputError("support plane: z must be finite");
  SupportCut c;
  c.z_m = z_m;
  int64_t crossings = 0;
  c.gradient = level_gradient_scale(f, level, &crossings);
  if (crossings == 0 || !(c.gradient > 0)) throw InputError("support plane: the field does not cross its level");
  for (int k = 0; k < f.dims.z(); ++k) {
    const double z = f.origin.z() + k * f.spacing;
    const double cap = level + c.gradient * (z - z_m);
    if (cap >= level + c.gradient * 3 * f.spacing) continue;  // the cut only acts near and below the plane
    for (int j = 0; j < f.dims.y(); ++j)
      for (int i = 0; i < f.dims.x(); ++i) {
        double& v = f.values[f.index(i, j, k)];
        if (v > cap) {
          v = cap;
          ++c.changed_points;
        }
      }
  }
  return c;
}

SupportFill fill_to_support_plane(ScalarGrid& samples, const ScalarGrid& decide, double level, double z_m,
                                  double contact_height_m) {
  if (!std::isfinite(z_m)) throw InputError("support plane: z must be finite");
  if (!(contact_height_m >= 0) || !std::isfinite(contact_height_m))
    throw InputError("support plane fill: the contact height must be finite and >= 0");
  if (samples.dims != decide.dims)
    throw InputError("support plane fill: the samples and the deciding field differ in size");
  SupportFill r;
  r.contact_height_m = contact_height_m;
  const double h = decide.spacing;
  const int nz = decide.dims.z();
  // First layer at or above the plane, and the last one within the contact height.
  const int k0 = std::max(0, int(std::ceil((z_m - decide.origin.z()) / h - 1e-6)));
  const int k1 = std::min(nz - 1, int(std::floor((z_m + contact_height_m - decide.origin.z()) / h + 1e-6)));
  if (contact_height_m == 0 || k0 > k1) return r;
  for (int i = 0; i < decide.dims.x(); ++i)
    for (int j = 0; j < decide.dims.y(); ++j) {
      int ks = -1;
      for (int k = k0; k <= k1 && ks < 0; ++k)
        if (decide.at(i, j, k) >= level) ks = k;
      if (ks < 0) continue;
      double inside = decide.at(i, j, ks);
      for (int k = ks + 1; k <= std::min(nz - 1, ks + 2); ++k) inside = std::max(inside, decide.at(i, j, k));
      bool filled = false;
      for (int k = std::max(0, k0 - 3); k < ks; ++k) {
        double& v = samples.values[samples.index(i, j, k)];
        if (v < inside) {
          v = inside;
          ++r.filled_points;
          filled = true;
        }
      }
      r.filled_columns += filled;
    }
  return r;
}

}  // namespace pong::surface
