// Our own concavity-driven approximate convex decomposition of a closed mesh into at most N convex
// pieces (the default of `pong surface decompose` where the benchmark shows it beats HACD).
//
// Written here in the spirit of two published methods (no code taken from them):
//  - V-HACD (K. Mamou, "Volumetric hierarchical approximate convex decomposition", Game Engine Gems 3,
//    2016): a voxelised solid is cut recursively by planes; a cut is judged by the volume its two
//    hulls add; the hulls are merged afterwards.
//  - CoACD (X. Wei et al., "Approximate convex decomposition for 3D meshes with collision-aware
//    concavity and tree search", SIGGRAPH 2022): the concavity of a part is Hausdorff-type,
//    max(h, k * R_v), h = the largest distance from the part's surface to the boundary of its
//    convex hull, R_v a volume term; connected components are separated after each cut.
//
// Pipeline (D = bounding-box diagonal of the mesh, h = voxel size = longest side / voxels):
//  1. Voxels: the exact signed distance of the mesh (datasets::GroundTruthSurface, AABB tree) at the
//     voxel centres; a voxel is solid when sd < (sqrt(3)/2) h, so thin walls stay connected. Each
//     solid voxel near the surface carries one surface sample: the closest point on the mesh. Its
//     volume share is clamp(1/2 - sd/h, 0, 1) h^3.
//  2. Cutting: a part is a 26-connected set of solid voxels. The part with the largest concavity
//     c = max(depth, outside, k * cbrt(vol(hull) - vol(part))) (kept parts: see 3) is cut by the best of the candidate planes
//     (3 axes + 3 principal axes of its samples, `candidates_per_axis` positions each, then a finer
//     search around the best); a plane's cost is max(c) over the resulting connected components plus
//     a tenth of their sum (candidates are judged on a lighter hull: every second sample, no caps,
//     each side whole; the chosen plane's sides are then split into components). outside = the
//     largest trilinearly interpolated voxel signed distance over 7 points per hull face (how far the
//     hull bulges out of the mesh, the "piece surface outside" target); depth = max over the part's samples of the distance to the boundary of the
//     hull (the hull is CGAL convex_hull_3 of the samples plus the centres of the part's inside voxels
//     next to a cut, so cut caps are in it). Candidates are evaluated in parallel (TBB), the choice is
//     made in candidate order, so results do not depend on the thread count. The parts that are kept
//     (not the candidates) get the exact outside instead: the exact signed distance of the mesh (AABB
//     tree) at the same hull points (the voxel estimate is off by up to ~sqrt(3) h, about 2% of D at
//     48 voxels, as large as the target), so which part is cut next and when to stop follow the target's
//     own measure. Cutting stops when every part has c <= concavity * D or there are `max_cut_parts` parts.
//  3. Parts on the full mesh: every part carries its pieces of the input triangles. A cut clips them
//     (Sutherland-Hodgman) and gives each clipped polygon to a component of its side: whole when all its
//     vertices' voxels belong to that component, else halved until they do or it is no longer than h,
//     then to the one holding the voxel of its centroid (a polygon lying in the plane: whole, to
//     the side behind it), so a kept part's hull is the hull of its polygons' vertices (plus its cap
//     voxel centres): the hull its piece will have, and the one its depth and outside are judged on
//     (on fine meshes, as a merge, on the hull of its extreme points in merge_directions directions
//     when it has more than merge_exact_points vertices; its excess volume on its voxel samples' hull,
//     the one consistent with the voxel volume). The
//     union of the pieces contains every mesh triangle: coverage holds by construction, whatever the
//     voxel size.
//  4. Merging: adjacent parts (26-neighbouring voxels) are merged, cheapest merged concavity first,
//     while there are more than N parts or the merged concavity stays <= merge_concavity * D. A merge
//     is judged on the hull the piece will have (the hull of the two groups' hull vertices) with the
//     exact outside term (the merged depth is judged on every second sample); when the two hulls have
//     more than merge_exact_points vertices (fine meshes), on the hull of their extreme points in
//     merge_directions fixed directions instead (inside the true hull and close to it; bounded cost).
//     Merges are evaluated lazily: every pair gets its cheap terms, a lower bound of its cost, and the
//     exact outside term only when it is the cheapest (same merges as a full evaluation). Merges whose
//     exact outside exceeds outside_limit * D come after all others (the target is on the outside). The exact
//     outside queries only the points whose proven upper bound (1-Lipschitz distance) can still win.
//     A piece is the hull of its group's leaf points.
//  5. Proxy (proxy_faces > 0, meshes with more triangles): what costs on fine meshes is the hulls of
//     the kept parts' polygons (thousands of points each, CGAL quickhull) and the exact outside's
//     queries of a large AABB tree. The hulls are then judged on an edge-collapsed copy of about
//     proxy_faces triangles (closed and manifold by construction; checked, else the mesh itself is
//     used): its triangles are the parts' polygons of steps 3-4 and its AABB tree answers the exact
//     outside. The voxels (step 1) stay the mesh's own: judged on a copy's voxels, the camera at 100k
//     triangles got stuck with single-leaf pieces 3-4.7% of D outside on two of four copies tried.
//     The mesh's own triangles are carried through the same cuts beside the copy's (the same owner
//     rule), and each piece is the hull of its leaves' mesh polygons and cap points: the union still
//     covers every triangle of the mesh. A piece can lie outside by about the copy's distance from the
//     mesh more than it was judged on.
//  6. Retry (retry_voxels): when the pieces lie more than outside_limit * D outside the mesh, by the
//     metrics' exact measure (convex_decomposition.h outside_pct), steps 1-5 are made again at each of
//     retry_voxels in turn (a count already tried is skipped) until an attempt is within it; the attempt
//     with the lowest outside is kept (the earlier on ties). The voxel size is the method's resolution,
//     and the outside figure does not fall monotonically with it (README Surface, "Session 17").
#pragma once

#include <cstdint>
#include <vector>

#include "datasets/core/json_io.h"
#include "surface/convex_decomposition.h"

namespace pong::surface {

struct ConcavityOptions {
  int max_pieces = 16;             // N; >= 1
  int voxels = 48;                 // voxels along the longest side of the bounding box; >= 8
  int max_cut_parts = 0;           // stop cutting at this many parts; 0 = 5 N
  double concavity = 0.005;        // stop cutting a part below this concavity (fraction of D)
  double merge_concavity = 0.002;  // keep merging below N while the merged concavity stays below this
  double volume_weight = 0.15;     // k in c = max(depth, outside, k cbrt(excess volume)) (CoACD's R_v weight)
  int candidates_per_axis = 7;     // plane positions per direction (6 directions)
  double outside_limit = 0.02;     // merges keeping a piece's exact outside <= this (fraction of D, the
                                   // issue's target (c)) go before any that does not, and pieces beyond it
                                   // start the retries (step 6); 0: concavity order only, no retry
  int merge_directions = 256;      // a merge of two hulls with more than merge_exact_points vertices is
  int merge_exact_points = 1024;   // judged on the hull of their extreme points in merge_directions
                                   // directions (bounded, whatever the mesh resolution), a smaller one on
                                   // all of them; merge_directions 0: always on all (slow on fine meshes)
  int64_t proxy_faces = 10000;     // > 0 and the mesh has more triangles: the hulls of cuts and merges
                                   // are judged on an edge-collapsed copy of about this many, while the
                                   // mesh's own triangles make the pieces (coverage of the mesh itself
                                   // stays by construction); 0: judged on the mesh. Step 5 above.
  // A decomposition with a piece more than outside_limit * D outside the mesh (exact, on the pieces)
  // is made again at each of these voxel counts in turn until one is within it; the lowest outside is
  // kept. Default: one retry at 80 (measured, README Surface "Session 17": the tape dispenser 2.61 ->
  // 1.63% of D; no retry when outside_limit is 0). Each entry >= 8.
  std::vector<int> retry_voxels = {80};
};

struct ConcavityStats {
  int voxels_solid = 0, surface_samples = 0, cuts = 0, parts_after_cutting = 0, merges = 0;
  int merge_hull_points_max = 0;    // the most points a judged merge hull was built from
  int exact_merge_evaluations = 0;  // merge candidates whose exact outside term was computed
  double seconds_voxels = 0, seconds_cutting = 0, seconds_merging = 0, seconds_pieces = 0;
  int64_t proxy_faces = 0;          // triangles of the edge-collapsed copy judged on (0: the mesh itself)
  double seconds_proxy = 0;         // making it (on one thread, beside the voxels: inside seconds_voxels)
  std::vector<int> piece_leaves;          // per piece (output order): how many leaves (cut parts) it merges
  std::vector<double> piece_concavity_m;  // per piece: the concavity it was judged on (m): a leaf's from
                                          // the cutting (on its own polygons' hull), a group's from its last merge
  struct Attempt {
    int voxels = 0;
    double outside_pct = 0;  // the pieces' exact outside (convex_decomposition.h outside_pct), % of D;
                             // NaN: the attempt failed (NumericalError) and the earlier pieces were kept
    double seconds = 0;      // the attempt and its measure
  };
  std::vector<Attempt> attempts;  // in order: options.voxels, then the retries made (ConcavityOptions::retry_voxels)
  int voxels_used = 0;            // the attempt kept (the other figures are its own)
  double outside_pct = 0;         // its outside, % of D
  Json attempts_json() const;  // [{voxels, outside_pct_of_diagonal (null: failed), seconds}]
  Json to_json() const;
};

// Throws InputError for N < 1, voxels or a retry voxel count < 8, an empty mesh or a mesh that is not
// closed / manifold / outward (check_mesh's problem is named); NumericalError when no piece of the first
// attempt has volume. `seconds`: the whole call (every attempt, the AABB tree, the outside measure);
// stats' seconds_* are the kept attempt's own.
// Deterministic: the same mesh and options give the same pieces, whatever the thread count.
std::vector<ConvexPiece> decompose_concavity(const TriangleMesh& mesh, const ConcavityOptions& options = {},
                                             double* seconds = nullptr, ConcavityStats* stats = nullptr);

}  // namespace pong::surface
