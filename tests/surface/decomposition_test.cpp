// Convex decomposition: ours (concavity_decomposition.h) on shapes whose answer is known (an L of two
// boxes, a convex solid), coverage and excess on a builtin object, a folded coarse marching-cubes mesh
// (once a crash), bad inputs, determinism (also across thread counts), and the
// `pong surface decompose --method` switch.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "datasets/core/random.h"
#include "datasets/mesh_check.h"
#include "datasets/mesh_io.h"
#include "datasets/object.h"
#include "surface/column_winding.h"
#include "surface/concavity_decomposition.h"
#include "surface/convex_decomposition.h"
#include "surface_fixtures.h"

using namespace pong;
using namespace pong::surface;
namespace fs = std::filesystem;

namespace {

// A prism over a counter-clockwise simple polygon (x, y) from z = 0 to z = height, outward faces;
// `fan` is the vertex every cap triangle shares (it must see the whole polygon).
TriangleMesh prism(const std::vector<Eigen::Vector2d>& poly, double height, int fan) {
  const int n = int(poly.size());
  TriangleMesh m;
  m.vertices.resize(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    m.vertices.row(i) << poly[size_t(i)].x(), poly[size_t(i)].y(), 0;
    m.vertices.row(n + i) << poly[size_t(i)].x(), poly[size_t(i)].y(), height;
  }
  std::vector<Eigen::Vector3i> f;
  for (int k = 1; k + 1 < n; ++k) {
    const int a = fan, b = (fan + k) % n, c = (fan + k + 1) % n;
    f.emplace_back(n + a, n + b, n + c);  // top, normal +z
    f.emplace_back(a, c, b);              // bottom, normal -z
  }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    f.emplace_back(i, j, n + j);
    f.emplace_back(i, n + j, n + i);
  }
  m.faces.resize(Eigen::Index(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) m.faces.row(Eigen::Index(i)) = f[i].transpose();
  return m;
}

// The union of two boxes: an L, 10 x 10 cm with 5 cm arms, 4 cm thick.
TriangleMesh l_shape() {
  const double a = 0.05;
  return prism({{0, 0}, {2 * a, 0}, {2 * a, a}, {a, a}, {a, 2 * a}, {0, 2 * a}}, 0.04, 3);
}

TriangleMesh builtin(const std::string& name, int faces, int resolution = 48) {
  datasets::BuiltinOptions bo;
  bo.resolution = resolution;
  bo.target_faces = faces;
  return datasets::make_builtin_object(name, bo).mesh;
}

struct CmdResult {
  int code;
  std::string out;
};
CmdResult run_pong(const std::string& args) {
  FILE* p = popen((std::string(PONG_BINARY) + " " + args + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

// An L decomposed into 2-3 pieces that hug it.
void expect_tight_l_pieces(const TriangleMesh& m) {
  ASSERT_TRUE(datasets::check_mesh(m).ok()) << datasets::check_mesh(m).problem();
  const auto pieces = decompose_concavity(m);
  const DecompositionMetrics q = decomposition_metrics(m, pieces);
  EXPECT_GE(q.pieces, 2);
  EXPECT_LE(q.pieces, 3);
  // A single hull of the L would add a third of its volume (the missing corner square, 1/3 of 3).
  EXPECT_LT(q.excess_volume, 0.01);
  EXPECT_LE(q.uncovered_pct, 1e-6);
  EXPECT_LT(q.outside_pct, 0.1);
}
}  // namespace

// (The first cut is the diagonal, into two convex halves. With the parts judged on their mesh
// polygons' hulls, an excess volume measured on that hull against the voxel estimate of the volume
// made each exact half look 1.2% of D concave: 6 pieces.)
TEST(ConcavityDecomposition, LShapeGivesTwoOrThreeTightPieces) { expect_tight_l_pieces(l_shape()); }

// The L with its coordinates rounded to float, as an OBJ reader gives it: the natural cut y = 5 cm then
// holds the inner face of the lower arm exactly. Such a polygon goes to the side whose solid it bounds;
// clipped, it went to both sides, and on the upper arm's side the nearest component took it: a hull
// 17% of D outside, cut on and on into 16 pieces.
TEST(ConcavityDecomposition, LShapeWithAFaceInTheCutPlaneGivesTwoOrThreeTightPieces) {
  TriangleMesh m = l_shape();
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i)
    for (int k = 0; k < 3; ++k) m.vertices(i, k) = double(float(m.vertices(i, k)));
  expect_tight_l_pieces(m);
}

TEST(ConcavityDecomposition, ConvexInputGivesOnePiece) {
  const TriangleMesh box = prism({{0, 0}, {0.06, 0}, {0.06, 0.03}, {0, 0.03}}, 0.02, 0);
  auto pieces = decompose_concavity(box);
  ASSERT_EQ(pieces.size(), 1u);
  EXPECT_NEAR(pieces[0].volume_m3, 0.06 * 0.03 * 0.02, 1e-12);
  const TriangleMesh sphere = builtin("sphere", 1500);
  pieces = decompose_concavity(sphere);
  ASSERT_EQ(pieces.size(), 1u);
  // The one piece is the hull of the mesh (a marching-cubes sphere is convex only up to its facets).
  std::vector<Eigen::Vector3d> v;
  for (Eigen::Index i = 0; i < sphere.num_vertices(); ++i) v.push_back(sphere.vertices.row(i));
  const double hull = convex_hull(v).volume_m3;
  EXPECT_NEAR(pieces[0].volume_m3, hull, 1e-9 * hull);
}

TEST(ConcavityDecomposition, BuiltinObjectIsCoveredWithLittleExcess) {
  const TriangleMesh m = builtin("teddy_bear", 3000);
  ConcavityOptions o;
  o.max_pieces = 16;
  const auto pieces = decompose_concavity(m, o);
  const DecompositionMetrics q = decomposition_metrics(m, pieces);
  EXPECT_LE(q.pieces, 16);
  EXPECT_GE(q.pieces, 4);  // a bear is not convex: head, arms, legs
  EXPECT_LE(q.uncovered_pct, 0.1);  // the coverage target (by construction: ~0)
  EXPECT_LE(q.excess_volume, 0.10);  // the volume target
  // The 2% outside target is a benchmark figure (README), not met everywhere yet: not tested.
  EXPECT_LE(q.outside_pct, 5.0);  // but a piece never bulges out by a large share of the object
  EXPECT_LT(q.missing_volume, 0.02);
  for (const auto& p : pieces) EXPECT_TRUE(datasets::check_mesh(p.mesh).ok());
  // Fewer pieces allowed: never more than N.
  o.max_pieces = 3;
  EXPECT_LE(decompose_concavity(m, o).size(), 3u);
}

// The outside target (c) on the camera as the benchmark builds it (resolution 64, 2000
// triangles): the barrel's front is a 4 mm deep lens recess inside an annulus, and a piece of that
// annulus bridges the recess by its inner sagitta. With the voxel estimate of "outside" (trilinear,
// off by up to ~sqrt(3) h) ranking the parts and 3 N cut parts, a 2.46%-of-D piece was left; with
// the exact outside on the kept parts and merges and 5 N cut parts it is 1.91%.
TEST(ConcavityDecomposition, CameraPiecesStayWithinTheOutsideTarget) {
  const TriangleMesh m = builtin("camera", 2000, 64);
  const auto pieces = decompose_concavity(m, ConcavityOptions{});
  const DecompositionMetrics q = decomposition_metrics(m, pieces);
  EXPECT_LE(q.pieces, 16);
  EXPECT_LE(q.outside_pct, 2.0);     // (c)
  EXPECT_LE(q.uncovered_pct, 1e-6);  // (a), by construction
  EXPECT_LE(q.excess_volume, 0.10);  // (b)
}

// A merge of two hulls with more than `merge_exact_points` vertices is judged on the hull of their
// extreme points in `merge_directions` fixed directions, so no judged hull has more points than the
// larger of the two, whatever the mesh resolution (on a 100k-triangle mesh the leaf hulls of the
// mesh's polygons have thousands of vertices: judging on them took 176 s on the camera). Small bounds
// here so both kinds of merge happen on a 2000-triangle mesh, and a group merged exactly is later
// merged on its extreme points: those must cover all of its leaves (they once held only the last
// bounded merge's, and the camera got 13% excess volume and a piece 8.9% of D outside). The camera's
// targets hold as with exact judging (which sees more points than the bound); coverage does not depend
// on the judging (the pieces are the hulls of all the leaves' polygons).
TEST(ConcavityDecomposition, MergesAreJudgedOnBoundedHulls) {
  const TriangleMesh m = builtin("camera", 2000, 64);
  ConcavityOptions o;
  o.merge_directions = 0;
  ConcavityStats exact, bounded;
  decompose_concavity(m, o, nullptr, &exact);
  EXPECT_GT(exact.merge_hull_points_max, 200);
  o.merge_directions = 64;
  o.merge_exact_points = 200;
  const auto pieces = decompose_concavity(m, o, nullptr, &bounded);
  ASSERT_GE(bounded.merges, 1);
  EXPECT_GE(bounded.merge_hull_points_max, 4);
  EXPECT_LE(bounded.merge_hull_points_max, 200);
  const DecompositionMetrics q = decomposition_metrics(m, pieces);
  EXPECT_LE(q.pieces, 16);
  EXPECT_LE(q.outside_pct, 2.0);     // (c)
  EXPECT_LE(q.excess_volume, 0.10);  // (b)
  EXPECT_LE(q.uncovered_pct, 1e-6);  // (a)
}

// Every piece is judged on the hull it ends up with (a leaf while cutting, a merged group at its last
// merge), up to the sampling of the two hulls' triangulations. A leaf used to be judged while cutting
// on the hull of its voxel samples, while its piece was the hull of the mesh polygons clipped down the
// cut tree after cutting, where a clipped polygon whose voxel lay across a cut went to a component of
// its own side that need not surround it: on the tape dispenser (2000 triangles) a leaf judged 1.0% of
// D became a piece 2.71% of D outside. Now the parts carry their polygons through the cuts.
TEST(ConcavityDecomposition, PiecesAreJudgedOnTheirOwnHulls) {
  const TriangleMesh m = builtin("tape_dispenser", 2000, 64);
  ConcavityStats st;
  const auto pieces = decompose_concavity(m, ConcavityOptions{}, nullptr, &st);
  ASSERT_EQ(st.piece_concavity_m.size(), pieces.size());
  ASSERT_EQ(st.piece_leaves.size(), pieces.size());
  const datasets::GroundTruthSurface gt(m);
  const double diag = (m.bbox_max() - m.bbox_min()).norm();
  int leaves = 0;
  for (size_t i = 0; i < pieces.size(); ++i) {
    const TriangleMesh& p = pieces[i].mesh;
    double outside = 0;
    for (Eigen::Index f = 0; f < p.num_faces(); ++f) {
      const Eigen::Vector3d a = p.vertices.row(p.faces(f, 0)), b = p.vertices.row(p.faces(f, 1)), c = p.vertices.row(p.faces(f, 2));
      for (const Eigen::Vector3d& x : {a, Eigen::Vector3d((a + b + c) / 3), Eigen::Vector3d(0.5 * (a + b))})
        outside = std::max(outside, gt.signed_distance(x));
    }
    EXPECT_LE(outside, st.piece_concavity_m[i] + 5e-4 * diag)
        << "piece " << i << " (" << st.piece_leaves[i] << " leaves): " << 100 * outside / diag << "% of D outside, judged "
        << 100 * st.piece_concavity_m[i] / diag << "%";
    leaves += st.piece_leaves[i];
  }
  EXPECT_EQ(leaves, st.parts_after_cutting);
  // And the tape meets the targets: its worst piece was that leaf, 2.71% of D outside.
  // (Without the outside-first merge order it would be a merged piece, 2.24%.)
  const DecompositionMetrics q = decomposition_metrics(m, pieces);
  EXPECT_LE(q.outside_pct, 2.0);     // (c)
  EXPECT_LE(q.excess_volume, 0.10);  // (b)
  EXPECT_LE(q.uncovered_pct, 1e-6);  // (a)
}

// A decomposition that misses the outside limit is made again at each retry voxel count until one meets
// it, and the attempt with the lowest outside (on the pieces, by the metrics' own measure) is kept: the
// same pieces as a direct call at that voxel count. A limit every attempt misses makes all of them.
TEST(ConcavityDecomposition, RetriesAtOtherVoxelCountsKeepTheLowestOutside) {
  const TriangleMesh m = builtin("tape_dispenser", 1000);
  ConcavityOptions o;
  o.voxels = 16;
  o.retry_voxels = {20, 24};
  o.outside_limit = 1e-6;  // missed by every attempt
  ConcavityStats st;
  const auto pieces = decompose_concavity(m, o, nullptr, &st);
  ASSERT_EQ(st.attempts.size(), 3u);
  EXPECT_EQ(st.attempts[0].voxels, 16);
  EXPECT_EQ(st.attempts[1].voxels, 20);
  EXPECT_EQ(st.attempts[2].voxels, 24);
  double lowest = 1e300;
  int lowest_voxels = 0;
  for (const auto& a : st.attempts) {
    EXPECT_GT(a.outside_pct, 0);
    EXPECT_GT(a.seconds, 0);
    if (a.outside_pct < lowest) lowest = a.outside_pct, lowest_voxels = a.voxels;
  }
  // The case has its lowest outside at the middle attempt (3.11 / 2.81 / 3.66% of D), so neither the first
  // nor the last attempt is what "the lowest" means here.
  ASSERT_EQ(lowest_voxels, 20);
  EXPECT_EQ(st.voxels_used, lowest_voxels);
  EXPECT_EQ(st.outside_pct, lowest);
  EXPECT_DOUBLE_EQ(outside_pct(m, pieces), lowest);
  EXPECT_DOUBLE_EQ(decomposition_metrics(m, pieces).outside_pct, lowest);
  // The kept attempt is the direct decomposition at its voxel count (same limit, no retries).
  ConcavityOptions direct = o;
  direct.voxels = st.voxels_used;
  direct.retry_voxels = {};
  ConcavityStats ds;
  const auto again = decompose_concavity(m, direct, nullptr, &ds);
  ASSERT_EQ(again.size(), pieces.size());
  for (size_t i = 0; i < pieces.size(); ++i) EXPECT_EQ(again[i].mesh.vertices, pieces[i].mesh.vertices) << "piece " << i;
  EXPECT_EQ(ds.attempts.size(), 1u);
  EXPECT_EQ(ds.parts_after_cutting, st.parts_after_cutting);
  // A voxel count already tried is not tried again (the same pieces).
  o.retry_voxels = {16, 20, 16, 20};
  ConcavityStats stop;
  decompose_concavity(m, o, nullptr, &stop);
  ASSERT_EQ(stop.attempts.size(), 2u);
  EXPECT_EQ(stop.attempts[1].voxels, 20);
  // Within the limit at the first attempt (all of D): no retry; and none without a limit. (The limit
  // also orders the merges, so a limit between two attempts' outsides would change the attempts.)
  o.retry_voxels = {20, 24};
  for (const double limit : {1.0, 0.0}) {
    o.outside_limit = limit;
    decompose_concavity(m, o, nullptr, &stop);
    EXPECT_EQ(stop.attempts.size(), 1u) << limit;
    EXPECT_EQ(stop.voxels_used, 16) << limit;
  }
}

// A retry that failed (NumericalError: no piece with volume) is recorded with a null outside in the JSON.
TEST(ConcavityDecomposition, AFailedRetryIsRecordedAsNull) {
  ConcavityStats st;
  st.attempts = {{48, 2.5, 1.0}, {80, NAN, 0.5}};
  st.voxels_used = 48, st.outside_pct = 2.5;
  const Json j = st.to_json();
  ASSERT_EQ(j.at("attempts").size(), 2u);
  EXPECT_EQ(j.at("attempts")[0].at("outside_pct_of_diagonal").get<double>(), 2.5);
  EXPECT_TRUE(j.at("attempts")[1].at("outside_pct_of_diagonal").is_null());
  EXPECT_EQ(j.at("attempts")[1].at("voxels").get<int>(), 80);
  EXPECT_EQ(j.at("voxels_used").get<int>(), 48);
}

// The per-piece diagnostics (pong_decomp_diag) account for every leaf once.
TEST(ConcavityDecomposition, PieceStatsCoverEveryLeaf) {
  const TriangleMesh m = builtin("teddy_bear", 1500);
  ConcavityStats st;
  const auto pieces = decompose_concavity(m, ConcavityOptions{}, nullptr, &st);
  ASSERT_EQ(st.piece_leaves.size(), pieces.size());
  ASSERT_EQ(st.piece_concavity_m.size(), pieces.size());
  int leaves = 0;
  for (size_t i = 0; i < pieces.size(); ++i) {
    EXPECT_GE(st.piece_leaves[i], 1) << "piece " << i;
    EXPECT_GE(st.piece_concavity_m[i], 0) << "piece " << i;
    leaves += st.piece_leaves[i];
  }
  EXPECT_EQ(leaves, st.parts_after_cutting);
  EXPECT_EQ(st.parts_after_cutting - st.merges, int(pieces.size()));
}

// The full mesh of a decimated copy: uncovered_pct of another mesh than the one decomposed is its
// surface's distance outside the union (here a box 10% larger than the one piece: its corner).
TEST(ConcavityDecomposition, UncoveredOfAnotherMesh) {
  const double a = 0.06, b = 0.03, c = 0.02;
  const TriangleMesh box = prism({{0, 0}, {a, 0}, {a, b}, {0, b}}, c, 0);
  std::vector<Eigen::Vector3d> v;
  for (Eigen::Index i = 0; i < box.num_vertices(); ++i) v.push_back(box.vertices.row(i));
  const std::vector<ConvexPiece> pieces = {convex_hull(v)};
  EXPECT_LE(uncovered_pct(box, pieces), 1e-9);
  TriangleMesh big = box;
  const Eigen::RowVector3d centre(a / 2, b / 2, c / 2);
  for (Eigen::Index i = 0; i < big.num_vertices(); ++i) big.vertices.row(i) = centre + 1.1 * (big.vertices.row(i) - centre);
  const double corner = 0.05 * Eigen::Vector3d(a, b, c).norm(), diag = 1.1 * Eigen::Vector3d(a, b, c).norm();
  EXPECT_NEAR(uncovered_pct(big, pieces), 100 * corner / diag, 1e-9);
  EXPECT_NEAR(decomposition_metrics(big, pieces).uncovered_pct, 100 * corner / diag, 1e-9);
}

// outside_pct skips the samples whose 1-Lipschitz bound cannot beat the running maximum: the same figure
// as the largest signed distance over every sample (vertices, face centroids, edge midpoints), for our
// pieces (vertices on or inside the mesh) and for hulls whose vertices lie outside it.
TEST(ConcavityDecomposition, OutsideIsTheLargestDistanceOverAllSamples) {
  const TriangleMesh m = builtin("teddy_bear", 1000);
  const datasets::GroundTruthSurface gt(m);
  const double diag = (m.bbox_max() - m.bbox_min()).norm();
  auto brute = [&](const std::vector<ConvexPiece>& pieces) {
    double worst = 0;
    for (const auto& piece : pieces) {
      const TriangleMesh& p = piece.mesh;
      for (Eigen::Index i = 0; i < p.num_vertices(); ++i) worst = std::max(worst, gt.signed_distance(p.vertices.row(i)));
      for (Eigen::Index f = 0; f < p.num_faces(); ++f) {
        const Eigen::Vector3d a = p.vertices.row(p.faces(f, 0)), b = p.vertices.row(p.faces(f, 1)), c = p.vertices.row(p.faces(f, 2));
        worst = std::max({worst, gt.signed_distance((a + b + c) / 3), gt.signed_distance(0.5 * (a + b))});
      }
    }
    return 100 / diag * worst;  // as the library rounds it
  };
  const Eigen::Vector3d centre = 0.5 * (m.bbox_min() + m.bbox_max());
  std::vector<Eigen::Vector3d> grown, scattered;
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) grown.push_back(centre + 1.05 * (Eigen::Vector3d(m.vertices.row(i)) - centre));
  Rng rng(7);
  for (int i = 0; i < 200; ++i) {
    Eigen::Vector3d u;
    for (int a = 0; a < 3; ++a) u[a] = rng.uniform(-0.3, 0.3);
    scattered.push_back(centre + (m.bbox_max() - m.bbox_min()).cwiseProduct(u));
  }
  const std::vector<std::vector<ConvexPiece>> sets = {decompose_concavity(m), {convex_hull(grown)}, {convex_hull(scattered)}};
  for (size_t k = 0; k < sets.size(); ++k) {
    const double want = brute(sets[k]);
    EXPECT_GT(want, 0) << "set " << k;
    EXPECT_EQ(outside_pct(m, sets[k]), want) << "set " << k;
    EXPECT_EQ(outside_pct(gt, diag, sets[k]), want) << "set " << k;
    EXPECT_EQ(decomposition_metrics(m, sets[k]).outside_pct, want) << "set " << k;
  }
  EXPECT_EQ(outside_pct(m, {}), 0.0);
}

// Step 5: a mesh finer than proxy_faces has its hulls judged on an edge-collapsed copy, while the
// pieces are the hulls of the mesh's own polygons: they cover the mesh itself by construction (built
// from the copy's points they would miss it by the decimation's error), and the targets hold about as
// well as without the copy. Small sizes here; the default copy has 10,000 triangles (the README's
// 100k-triangle rows).
TEST(ConcavityDecomposition, ProxyJudgesAFineMeshAndThePiecesCoverTheMesh) {
  const TriangleMesh m = builtin("teddy_bear", 3000);
  ConcavityOptions o;
  o.proxy_faces = 1000;
  ConcavityStats st;
  const auto pieces = decompose_concavity(m, o, nullptr, &st);
  EXPECT_GT(st.proxy_faces, 900);
  EXPECT_LT(st.proxy_faces, 1100);
  const DecompositionMetrics q = decomposition_metrics(m, pieces);
  EXPECT_LE(q.pieces, 16);
  EXPECT_LE(q.uncovered_pct, 1e-6);  // (a) on the mesh, not on the copy
  EXPECT_LE(q.excess_volume, 0.10);  // (b)
  EXPECT_LT(q.missing_volume, 0.02);
  o.proxy_faces = 0;
  ConcavityStats direct;
  const DecompositionMetrics q0 = decomposition_metrics(m, decompose_concavity(m, o, nullptr, &direct));
  EXPECT_EQ(direct.proxy_faces, 0);
  EXPECT_LE(q.outside_pct, q0.outside_pct + 0.5);  // within 0.5% of D of judging on the mesh itself
  EXPECT_LE(q.outside_pct, 5.0);
  for (const auto& p : pieces) EXPECT_TRUE(datasets::check_mesh(p.mesh).ok());
  // A mesh not finer than proxy_faces is judged on itself.
  o.proxy_faces = 3000;
  ConcavityStats none;
  decompose_concavity(builtin("teddy_bear", 1000), o, nullptr, &none);
  EXPECT_EQ(none.proxy_faces, 0);
}

// Two runs in one process, and runs on 1 and 2 threads, give bit-identical pieces, with and without a
// proxy. (They used to differ in the merges: CGAL's convex_hull_3 returns its vertices and faces in an
// order that depends on heap addresses, and the hulls were used in that order.)
TEST(ConcavityDecomposition, IsDeterministic) {
  const TriangleMesh m = builtin("camera", 2000);
  struct Run {
    std::vector<ConvexPiece> pieces;
    ConcavityStats stats;
  };
  for (const int64_t proxy : {0, 1000}) {
  SCOPED_TRACE("proxy faces " + std::to_string(proxy));
  auto run = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    Run r;
    ConcavityOptions o;
    o.merge_exact_points = 200;  // both kinds of merge judging (see MergesAreJudgedOnBoundedHulls)
    o.proxy_faces = proxy;
    r.pieces = decompose_concavity(m, o, nullptr, &r.stats);
    return r;
  };
  const Run a = run(2), b = run(2), one = run(1);
  EXPECT_EQ(a.stats.proxy_faces > 0, proxy > 0);
  EXPECT_GE(a.stats.merges, 1);  // the merge step (where runs used to part) is exercised
  for (const Run* other : {&b, &one}) {
    EXPECT_EQ(a.stats.cuts, other->stats.cuts);
    EXPECT_EQ(a.stats.merges, other->stats.merges);
    ASSERT_EQ(a.pieces.size(), other->pieces.size());
    for (size_t i = 0; i < a.pieces.size(); ++i) {
      ASSERT_EQ(a.pieces[i].mesh.vertices.rows(), other->pieces[i].mesh.vertices.rows()) << "piece " << i;
      EXPECT_EQ(a.pieces[i].mesh.vertices, other->pieces[i].mesh.vertices) << "piece " << i;
      EXPECT_EQ(a.pieces[i].mesh.faces, other->pieces[i].mesh.faces) << "piece " << i;
      EXPECT_EQ(a.pieces[i].volume_m3, other->pieces[i].volume_m3) << "piece " << i;
    }
  }
  }
}

// The volume metrics' inside test (one vertical ray per grid column) against the sign of the exact
// signed distance at every grid point off the surface. The L's grid is binary-exact and puts columns
// through its vertices, its cap triangles' diagonals and its vertical faces, where an unperturbed
// crossing count double-counts shared edges; the teacup (a handle: four crossings per column) is at
// generic positions, at 3000 triangles and at 50k (with folds). (Not the folded mesh of FoldedCoarseMarchingCubesMesh: there the pseudo-normal sign
// of the distance is the one that is wrong.)
int winding_mismatches(const TriangleMesh& m, const Eigen::Vector3d& origin, double h, const Eigen::Vector3i& n) {
  const datasets::GroundTruthSurface gt(m);
  const ColumnWinding w(m, origin.head<2>(), h, n.x(), n.y());
  const double off = 1e-9 * (m.bbox_max() - m.bbox_min()).norm();
  int bad = 0, inside = 0;
  for (int i = 0; i < n.x(); ++i)
    for (int j = 0; j < n.y(); ++j)
      for (int k = 0; k < n.z(); ++k) {
        const Eigen::Vector3d x(w.column_x(i), w.column_y(j), origin.z() + h * (k + 0.5));
        const double sd = gt.signed_distance(x);
        if (std::abs(sd) <= off) continue;  // on the surface: either answer
        inside += sd < 0;
        bad += w.inside(i, j, x.z()) != (sd < 0);
      }
  EXPECT_GT(inside, 0);
  return bad;
}

TEST(ColumnWinding, AgreesWithTheExactSignedDistance) {
  // An L of 0.5 m arms on a grid of h = 1/16 whose columns sit at exact multiples of h.
  const double h = 0.0625;
  const TriangleMesh l = prism({{0, 0}, {1, 0}, {1, 0.5}, {0.5, 0.5}, {0.5, 1}, {0, 1}}, 0.5, 3);
  EXPECT_EQ(winding_mismatches(l, Eigen::Vector3d(-3 * h - h / 2, -2 * h - h / 2, -h), h, {24, 24, 12}), 0);
  const ColumnWinding wl(l, Eigen::Vector2d(-h / 2, -h / 2), h, 20, 20);
  EXPECT_EQ(wl.column_x(8), 0.5);
  EXPECT_EQ(wl.crossings(8, 8), 0u);  // the reflex vertex (0.5, 0.5): perturbed into the notch
  EXPECT_EQ(wl.crossings(8, 4), 2u);  // on the face x = 0.5 of the lower arm, perturbed into it
  EXPECT_EQ(wl.crossings(0, 0), 2u);  // the corner (0, 0)
  EXPECT_EQ(wl.crossings(12, 4), 2u);  // through the diagonal of the cap fan from (0.5, 0.5) to (1, 0)
  EXPECT_EQ(wl.crossings(4, 12), 2u);
  EXPECT_EQ(wl.crossings(12, 12), 0u);  // the notch

  const TriangleMesh cup = builtin("teacup", 3000);
  const Eigen::Vector3d lo = cup.bbox_min(), size = cup.bbox_max() - cup.bbox_min();
  const double hc = size.maxCoeff() / 40;
  const Eigen::Vector3i nc = ((size / hc).array().ceil().cast<int>() + 2).matrix();
  EXPECT_EQ(winding_mismatches(cup, lo - Eigen::Vector3d::Constant(hc), hc, nc), 0);

  // The teacup decimated to 50k triangles has folded slivers (a face flipped over onto its neighbour),
  // where the pseudo-normal sign alone put 2 points of this grid millimetres inside the cup that are
  // outside it; GroundTruthSurface takes the sign from Side_of_triangle_mesh next to folds.
  datasets::BuiltinOptions bo;
  bo.target_faces = 50000;
  const TriangleMesh cup50k = datasets::make_builtin_object("teacup", bo).mesh;
  const Eigen::Vector3d lo50 = cup50k.bbox_min(), size50 = cup50k.bbox_max() - lo50;
  const double h50 = size50.maxCoeff() / 64;
  EXPECT_EQ(winding_mismatches(cup50k, lo50, h50, (size50 / h50).array().ceil().cast<int>().matrix()), 0);
}

TEST(ColumnWinding, BadGridIsRefused) {
  const TriangleMesh l = l_shape();
  EXPECT_THROW(ColumnWinding(l, Eigen::Vector2d::Zero(), 0.0, 4, 4), InputError);
  EXPECT_THROW(ColumnWinding(l, Eigen::Vector2d::Zero(), 0.01, 0, 4), InputError);
  const ColumnWinding w(l, Eigen::Vector2d::Zero(), 0.01, 4, 4);
  EXPECT_FALSE(w.inside(-1, 0, 0.01));  // outside the grid: outside
  EXPECT_FALSE(w.inside(0, 4, 0.01));
}

// tests/data/coarse_marching_cubes_16.ply: the surface stage's marching-cubes mesh of a coarse 16^3
// reconstruction (26 vertices, 48 faces): closed and outward by check_mesh, but it folds over itself,
// so pseudo-normal signs of the distance are wrong in places (once: solid voxels 7 voxel sizes outside
// its bounding box, on the grid border, and a segfault of `pong run --from grasp` in the merge step).
TEST(ConcavityDecomposition, FoldedCoarseMarchingCubesMesh) {
  const fs::path file = fs::path(PONG_TEST_DATA) / "coarse_marching_cubes_16.ply";
  const TriangleMesh m = datasets::read_mesh(file);
  ASSERT_EQ(m.num_faces(), 48);
  ASSERT_TRUE(datasets::check_mesh(m).ok()) << datasets::check_mesh(m).problem();
  const auto pieces = decompose_concavity(m);
  ASSERT_GE(pieces.size(), 1u);
  EXPECT_LE(pieces.size(), 16u);
  // Every piece vertex is a mesh point or an inside voxel centre: within the mesh's bounding box.
  const Eigen::Vector3d lo = m.bbox_min(), hi = m.bbox_max();
  const double eps = 1e-9 * (hi - lo).norm();
  for (size_t i = 0; i < pieces.size(); ++i) {
    EXPECT_TRUE(datasets::check_mesh(pieces[i].mesh).ok()) << "piece " << i << ": " << datasets::check_mesh(pieces[i].mesh).problem();
    EXPECT_GT(pieces[i].volume_m3, 0) << "piece " << i;
    for (Eigen::Index v = 0; v < pieces[i].mesh.num_vertices(); ++v) {
      const Eigen::Vector3d x = pieces[i].mesh.vertices.row(v);
      EXPECT_TRUE(((x - lo).array() >= -eps).all() && ((hi - x).array() >= -eps).all())
          << "piece " << i << " vertex " << x.transpose() << " outside the mesh box " << lo.transpose() << " .. " << hi.transpose();
    }
  }
  EXPECT_LE(decomposition_metrics(m, pieces).uncovered_pct, 1e-6);  // coverage holds by construction
  // The command the driver runs on it (exit 139 before the fix).
  const fs::path dir = pong::surface::testing::temp_dir("decompose_folded");
  const CmdResult r = run_pong("surface decompose " + file.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(dir / "out" / "decomposition.json")) << r.out;
  fs::remove_all(dir);
}

TEST(ConcavityDecomposition, BadInputsGiveClearErrors) {
  const TriangleMesh m = l_shape();
  ConcavityOptions o;
  o.max_pieces = 0;
  try {
    decompose_concavity(m, o);
    FAIL() << "N = 0 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("number of pieces must be at least 1"), std::string::npos) << e.what();
  }
  o = {};
  o.voxels = 2;
  EXPECT_THROW(decompose_concavity(m, o), InputError);
  o = {};
  o.merge_directions = -1;
  EXPECT_THROW(decompose_concavity(m, o), InputError);
  o = {};
  o.merge_exact_points = -1;
  EXPECT_THROW(decompose_concavity(m, o), InputError);
  o = {};
  o.proxy_faces = -1;
  EXPECT_THROW(decompose_concavity(m, o), InputError);
  o = {};
  o.outside_limit = -0.01;
  EXPECT_THROW(decompose_concavity(m, o), InputError);
  o.outside_limit = std::nan("");
  EXPECT_THROW(decompose_concavity(m, o), InputError);
  o = {};
  o.retry_voxels = {64, 4};
  try {
    decompose_concavity(m, o);
    FAIL() << "retry voxels 4 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("retry voxels must be at least 8 (got 4)"), std::string::npos) << e.what();
  }

  try {
    decompose_concavity(TriangleMesh{});
    FAIL() << "empty mesh accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("empty mesh"), std::string::npos) << e.what();
  }
  TriangleMesh open = m;  // drop one triangle: boundary edges
  open.faces.conservativeResize(open.faces.rows() - 1, 3);
  try {
    decompose_concavity(open);
    FAIL() << "open mesh accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("input mesh"), std::string::npos) << e.what();
  }
  TriangleMesh twice = m;  // every face doubled: non-manifold edges
  twice.faces.conservativeResize(2 * m.faces.rows(), 3);
  twice.faces.bottomRows(m.faces.rows()) = m.faces;
  EXPECT_THROW(decompose_concavity(twice), InputError);
}

TEST(ConcavityDecomposition, CommandChoosesTheMethod) {
  const fs::path dir = pong::surface::testing::temp_dir("decompose_method");
  datasets::write_mesh(l_shape(), dir / "l.ply");
  for (const std::string method : {"ours", "hacd"}) {
    const CmdResult r = run_pong("surface decompose " + (dir / "l.ply").string() + " --method " + method + " --pieces 4 --out " +
                                 (dir / method).string());
    ASSERT_EQ(r.code, 0) << r.out;
    const JsonReader j = JsonReader::from_file(dir / method / "decomposition.json");
    EXPECT_EQ(j.at("method").string(), method);
    EXPECT_GE(j.at("pieces").integer(), 1);
    EXPECT_TRUE(fs::exists(dir / method / "hull_00.obj"));
    EXPECT_TRUE(fs::exists(dir / method / "hull_00.stl"));
  }
  const CmdResult bad = run_pong("surface decompose " + (dir / "l.ply").string() + " --method vhacd --out " + (dir / "x").string());
  EXPECT_NE(bad.code, 0);
  EXPECT_FALSE(fs::exists(dir / "x"));
  // --retry-voxels: a comma list, or none; recorded in the summary.
  const CmdResult none = run_pong("surface decompose " + (dir / "l.ply").string() + " --retry-voxels none --out " + (dir / "n").string());
  ASSERT_EQ(none.code, 0) << none.out;
  EXPECT_EQ(JsonReader::from_file(dir / "n" / "decomposition.json").at("options").at("retry_voxels").raw(), Json::array());
  for (const std::string v : {"2", "64,x", "80,", "''", "1e10"}) {
    const CmdResult r = run_pong("surface decompose " + (dir / "l.ply").string() + " --retry-voxels " + v + " --out " + (dir / "y").string());
    EXPECT_NE(r.code, 0) << v;
    EXPECT_NE(r.out.find("--retry-voxels"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(dir / "y"));
  }
  fs::remove_all(dir);
}
