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

}  // namespace pong::surface
