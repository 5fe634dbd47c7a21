#include "reconstruct/memory.h"

#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "reconstruct/fit.h"

namespace pong::reconstruct {

MemoryEstimate estimate_memory(const Eigen::Vector3i& dims, int64_t pixels, const FitOptions& o) {
  MemoryEstimate m;
  m.cells = dims.maxCoeff() - 1;
  m.points = int64_t(dims.x()) * dims.y() * dims.z();
  // Grid (float x 4), occupancy (1 byte per cell), parameter map (4 + 8 bytes per point), the
  // visual hull and a copy made while upsampling.
  m.grid_bytes = m.points * (2 * 4 * kChannels + 2 + 12);
  const int64_t params = m.points * kChannels;
  const int max_rays = o.rays.empty() ? 0 : *std::max_element(o.rays.begin(), o.rays.end());
  if (o.solver == Solver::kLbfgs) {
    // x, the L-BFGS history (2 vectors per rank), ~10 vectors inside Ceres' line search and
    // minimiser, one gradient buffer per thread.
    m.solver_bytes = params * 8 * (2 * o.lbfgs_rank + 10 + o.threads + 1);
  } else {
    // Per ray: up to ~4 new points per cell crossed along the diagonal, a 4 x 4 Jacobian block each
    // (doubles), Ceres' own copies (x3); TV: 3 edges per point, each a residual block (~400 B).
    const int64_t blocks_per_ray = int64_t(4 * 1.8 * m.cells);
    m.solver_bytes = int64_t(max_rays) * blocks_per_ray * 16 * 8 * 3 + m.points * 3 * 400 + params * 8 * 8;
  }
  m.image_bytes = pixels * 4 * 4 + int64_t(max_rays) * 80;
  m.total_bytes = m.grid_bytes + m.solver_bytes + m.image_bytes + (64 << 20);  // + code, TBB, buffers
  return m;
}

int64_t available_memory_bytes() {
  std::ifstream f("/proc/meminfo");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("MemAvailable:", 0) == 0) {
      std::istringstream ss(line.substr(13));
      int64_t kb = 0;
      ss >> kb;
      return kb * 1024;
    }
  }
  return 0;
}

int64_t peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return int64_t(u.ru_maxrss) * 1024;  // Linux: kilobytes
}

double process_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::string format_bytes(int64_t b) {
  char buf[64];
  if (b >= (int64_t(1) << 30))
    std::snprintf(buf, sizeof buf, "%.2f GB", b / double(int64_t(1) << 30));
  else
    std::snprintf(buf, sizeof buf, "%.1f MB", b / double(1 << 20));
  return buf;
}

}  // namespace pong::reconstruct
