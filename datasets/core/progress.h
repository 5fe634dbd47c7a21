// Progress output for long work, on stderr (stdout is left for results):
//   [capture] render 12/64 views  1.4 s elapsed, ~6.1 s left
// Prints at most every `interval_s` seconds and always the last step; silent when quiet.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace pong {

class Progress {
 public:
  Progress(std::string stage, std::string what, long total, bool quiet = false, double interval_s = 1.0)
      : stage_(std::move(stage)), what_(std::move(what)), total_(total), quiet_(quiet), interval_(interval_s),
        start_(Clock::now()), last_(start_ - std::chrono::hours(1)) {}

  // Reports that `done` of `total` steps are finished; `extra` is appended (e.g. "loss 0.012").
  void update(long done, const std::string& extra = "") {
    if (quiet_) return;
    const auto now = Clock::now();
    if (done < total_ && std::chrono::duration<double>(now - last_).count() < interval_) return;
    last_ = now;
    const double elapsed = seconds();
    std::string eta;
    if (done > 0 && done < total_) {
      char buf[64];
      std::snprintf(buf, sizeof buf, ", ~%.1f s left", elapsed * (total_ - done) / done);
      eta = buf;
    }
    std::fprintf(stderr, "[%s] %s %ld/%ld  %.1f s elapsed%s%s%s\n", stage_.c_str(), what_.c_str(), done, total_,
                 elapsed, eta.c_str(), extra.empty() ? "" : "  ", extra.c_str());
  }
  double seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  using Clock = std::chrono::steady_clock;
  std::string stage_, what_;
  long total_;
  bool quiet_;
  double interval_;
  Clock::time_point start_, last_;
};

}  // namespace pong
