// Input and output of `pong grasp eval`.
//
// Input (grasps.json): either one grasp object or {"grasps": [grasp, ...]}, with optional settings at
// the top level (command-line options override them):
//   {
//     "mu": 0.7,                  // friction coefficient (> 0), default 0.7
//     "n_s": 4,                   // pyramid sides (>= 3), default 4
//     "K": 8,                     // PONG search directions (>= 3), default 8
//     "nodes": 16,                // Gauss-Legendre nodes per edge (2..64), default 16
//     "torque_origin": [0,0,0],   // torque reference point (m), default the origin
//     "torque_scale": 1.0,        // torque divisor (m) for Ferrari-Canny, default 1
//     "grasps": [{
//       "name": "top pinch",              // optional, default "grasp <index>"
//       "contacts": [[x,y,z], ...],       // n_f >= 2 contact points (m, object frame)
//       "normals":  [[x,y,z], ...],       // inward unit normals, one per contact
//       "t1": [[x,y,z], ...],             // optional tangent axis 1 (sigma1 direction), unit, _|_ n
//       "t2": [[x,y,z], ...],             // optional tangent axis 2; default n x t1
//                                         // (no t1: FRoGGeR's frame, see contact_model.h)
//       "sigmas": [[s1,s2], ...]          // optional normal uncertainty per contact (> 0)
//       // or "sigma": 0.3                // the same sigma for both axes of every contact
//     }]
//   }
// Without sigmas (and without --sigma) PONG and Monte Carlo are skipped for that grasp.
//
// Output (metrics.json):
//   {"settings": {mu, n_s, K, nodes, torque_origin, torque_scale, mc_samples, seed},
//    "grasps": [{"name", "n_f",
//      "min_weight": {"l_star", "lbar_star", "force_closure", "degenerate", "reason"},
//      "ferrari_canny_l1": {"epsilon", "force_closure", "facets", "reason"},
//      "pong": {"L_fc", "status", "reason", "lbar_star", "per_finger": [P_i], "theta": [[theta_ik, k]...per i],
//               "gradient_valid", "gradient_note",
//               "gradient": {"x", "n", "t1", "t2": [[3] per i], "sigma": [[2] per i]}}   (with --gradient)
//               or null when skipped,
//      "monte_carlo": {"p", "standard_error", "samples", "hits", "strict"} or null}]}
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "datasets/core/json_io.h"
#include "grasp/contact_model.h"
#include "grasp/ferrari_canny.h"
#include "grasp/min_weight.h"
#include "grasp/monte_carlo.h"
#include "grasp/pong_bound.h"

namespace pong::grasp {

struct GraspSpec {
  std::string name;
  ContactSet contacts;
  std::optional<Eigen::Matrix2Xd> sigmas;
};

struct GraspFile {
  PyramidOptions pyramid;
  PongOptions pong;
  std::vector<GraspSpec> grasps;
};

// Parses and validates (InputError "file: grasps[1].normals[2]: not unit length ...").
GraspFile parse_grasp_json(const std::string& text, const std::string& name);
GraspFile read_grasp_file(const std::filesystem::path& path);

struct EvalSettings {
  bool gradient = false;          // include the PONG gradient in the output
  int64_t mc_samples = 0;         // Monte Carlo samples per grasp (0: off)
  uint64_t seed = 1;              // Monte Carlo seed (std::mt19937_64), grasp g uses seed + g
  std::optional<double> sigma;    // default sigma for grasps without sigmas
};

struct GraspMetrics {
  std::string name;
  int n_f = 0;
  MinWeightResult min_weight;
  FerrariCannyResult ferrari_canny;
  std::optional<PongResult> pong;
  std::optional<MonteCarloResult> monte_carlo;
};

std::vector<GraspMetrics> evaluate_grasps(const GraspFile& file, const EvalSettings& settings);
Json metrics_to_json(const GraspFile& file, const EvalSettings& settings, const std::vector<GraspMetrics>& metrics);
// A readable table, one line per grasp.
std::string metrics_table(const std::vector<GraspMetrics>& metrics);

}  // namespace pong::grasp
