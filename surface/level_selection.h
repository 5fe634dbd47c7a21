// Choosing the density level of the surface. The PONG authors picked it by hand per object and
// reported failures from over/undershooting it (Sec. V, hardware); here the automatic choice is the
// default and every choice is reported (surface.json "level").
//
// Methods (on the smoothed density of density_surface.h):
//  - user: a given level; checked to cross the density (InputError otherwise).
//  - gradient (automatic, needs only the grid): the level whose level set has the largest mean
//    |grad rho|, i.e. where the density changes fastest (the middle of the transition from empty
//    space to the object; for a symmetric blur of an occupancy it is the half-maximum, the blurred
//    boundary's true position). The mean is over grid edges crossing the level, with |grad rho| by
//    central differences averaged over the edge's two points.
//  - silhouettes (automatic, needs a capture with masks; the default when one is available): for
//    each masked view, rays through a regular subset of pixel centres (pinhole model; frames with
//    distortion are skipped) record the maximum density along the ray inside the grid; a pixel is
//    in the silhouette of level L when that maximum exceeds L. The level maximising the mean
//    intersection-over-union with the masks wins; among levels within `plateau` of the best IoU
//    (silhouettes are often flat over a range of levels) the gradient criterion decides.
// Candidate levels: `candidates` values spaced geometrically between 1e-3 and 0.999 of the density
// maximum (densities span orders of magnitude).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "capture/camera.h"
#include "datasets/core/json_io.h"
#include "surface/bspline_grid.h"

namespace pong::surface {

enum class LevelMethod { kUser, kGradient, kSilhouettes };
std::string level_method_name(LevelMethod m);  // "user", "gradient", "silhouettes"

struct LevelOptions {
  std::optional<double> user_level;            // set: method user
  const capture::Capture* capture = nullptr;   // with masks: method silhouettes (world units x metres_per_unit = metres)
  int candidates = 96;
  int rays_per_view = 4096;                    // pixel subset per view (regular stride)
  double plateau = 0.002;                      // IoU tolerance of the silhouette plateau
};

struct LevelChoice {
  double level = 0;
  LevelMethod method = LevelMethod::kGradient;
  std::string reason;                 // one line saying how it was chosen
  double gradient_score = 0;          // mean |grad rho| on the chosen level set (density / m)
  double silhouette_iou = -1;         // mean IoU with the masks (-1: not used)
  int views_used = 0;
  std::vector<double> candidate_levels, gradient_scores, silhouette_ious;  // the curves

  Json to_json() const;
};

// Throws InputError: "no level crossing" when the density is constant or has no positive maximum
// (an empty grid), "no surface at density level L" for a user level outside the density's range,
// and for a capture whose masks cannot be read or with no usable masked frames (silhouettes asked
// for explicitly through the capture pointer).
LevelChoice select_level(const ScalarGrid& smoothed_density, const LevelOptions& options);

// Mean |grad rho| over grid edges crossing each level (0 where no edge crosses). Exposed for tests.
std::vector<double> gradient_scores(const ScalarGrid& density, const std::vector<double>& levels);

}  // namespace pong::surface
