// Peak memory of a fit, estimated before any work so an impossible resolution is refused at once.
// The estimate is an upper bound that assumes every grid point is active (the occupancy usually
// keeps a fraction): grid floats, the parameter vector and its L-BFGS history / Ceres line-search
// vectors / per-thread gradient buffers, or for LM-CGNR the Jacobian of the ray subset; decoded images.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

namespace pong::reconstruct {

struct FitOptions;

struct MemoryEstimate {
  int cells = 0;               // along the longest side
  int64_t points = 0;
  int64_t grid_bytes = 0, solver_bytes = 0, image_bytes = 0, total_bytes = 0;
};

// For a finest-level grid of `dims` points, `pixels` decoded pixels (train + test).
MemoryEstimate estimate_memory(const Eigen::Vector3i& dims, int64_t pixels, const FitOptions& options);

// MemAvailable from /proc/meminfo (bytes); 0 when unknown.
int64_t available_memory_bytes();
// Peak resident set size of this process so far (bytes).
int64_t peak_rss_bytes();

// User + system CPU time of this process so far (s): with other work on the machine, wall time
// alone overstates what a fit costs.
double process_cpu_seconds();

std::string format_bytes(int64_t bytes);

}  // namespace pong::reconstruct
