// Deterministic random numbers for the whole project. Every random choice takes an Rng (or a key)
// passed in, seeded from the run's recorded seed. The generators are defined here, not by the
// standard library's distributions (whose output differs between implementations), so the same
// seed gives the same numbers on every machine.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

namespace pong {

// splitmix64 finaliser: a good 64-bit mix, usable as a counter-based generator (hash of a key).
constexpr uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Uniform in (0, 1) from a key (never exactly 0 or 1).
inline double uniform_from_key(uint64_t key) {
  return (static_cast<double>(mix64(key) >> 11) + 0.5) * 0x1.0p-53;
}

// Standard normal from a key (Box-Muller on two derived uniforms).
inline double normal_from_key(uint64_t key) {
  const double u1 = uniform_from_key(key), u2 = uniform_from_key(key ^ 0xa0761d6478bd642fULL);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

// A sequential generator: state advances by a fixed odd constant (splitmix64).
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(mix64(seed ^ 0x2545f4914f6cdd1dULL)) {}
  uint64_t next() { return mix64(state_ += 0x9e3779b97f4a7c15ULL); }
  double uniform() { return (static_cast<double>(next() >> 11) + 0.5) * 0x1.0p-53; }  // (0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double normal() { return normal_from_key(next()); }
  // Integer in [0, n), n > 0 (multiply-shift; bias below 2^-32 for n < 2^32).
  uint64_t below(uint64_t n) { return static_cast<uint64_t>((static_cast<unsigned __int128>(next()) * n) >> 64); }
  // An independent stream for sub-task `index` (e.g. one per view or per object).
  Rng fork(uint64_t index) const { return Rng(state_ ^ mix64(index + 0x632be59bd9b4e019ULL)); }

 private:
  uint64_t state_;
};

}  // namespace pong
