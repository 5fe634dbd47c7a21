// The run report: runs/<name>/report.html, one self-contained HTML file that opens offline (images
// embedded as base64 PNG, inline CSS, no scripts, no external URLs). What a person looks at first:
//   - the run summary: every stage's status, time and figures (from run.json), and the failure, if any;
//   - capture: a contact sheet of the capture images;
//   - reconstruct: held-out renders beside their ground-truth images with per-view PSNR, orbit renders;
//   - surface: the mesh coloured by the eq. 12 sigma (curvature.ply; max(sigma1, sigma2)) and the convex
//     pieces in distinct colours, both ray-traced with the capture stage's Embree renderer from three views;
//   - grasp / execute: the grasps.json table, grasp previews, a trajectory plot from trajectory.csv and
//     simulation frames, filled in when those files exist (placeholders saying what is missing otherwise).
// Every section reads only files; a missing or unreadable file turns into a note in its section, never a
// failed report (the report must also describe failed and partial runs).
#pragma once

#include <filesystem>
#include <string>

namespace pong::tools {

struct ReportOptions {
  int max_contact_images = 24;   // thumbnails on the capture contact sheet
  int thumbnail_px = 96;
  int max_heldout_views = 8;
  int mesh_view_px = 300;        // size of each mesh / pieces render
  int max_sim_frames = 8;
};

// Writes <run_dir>/report.html (atomically) and returns its path. Throws InputError when run_dir has
// no run.json (nothing to report), IoError when the report cannot be written.
std::filesystem::path write_report(const std::filesystem::path& run_dir, const ReportOptions& options = {});

}  // namespace pong::tools
