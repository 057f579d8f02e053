#pragma once
// Deterministic draws for the fuzz sweeps (test_fuzz_scenes, test_fuzz_config), and the
// environment overrides that turn a sweep into a longer campaign.
#include <cstdint>
#include <cstdlib>
#include <random>

namespace fallens::testing {

// Draws from std::mt19937_64 by hand: its output is fixed by the standard, while the
// distributions are implementation-defined and would sweep other cases on another library.
class Draw {
 public:
  explicit Draw(uint64_t seed) : rng_(seed) {}
  double u() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double u(double a, double b) { return a + (b - a) * u(); }
  int64_t i(int64_t a, int64_t b) { return a + static_cast<int64_t>(rng_() % uint64_t(b - a + 1)); }
  bool chance(double p) { return u() < p; }
  uint64_t bits() { return rng_(); }
  // A value in [a, b] that is often an edge: the edges (eps = 0 or 1, mu = 0) are where
  // collision rules and predictors have their special cases.
  double edgy(double a, double b) {
    const double r = u();
    return r < 0.15 ? a : r < 0.30 ? b : u(a, b);
  }

 private:
  std::mt19937_64 rng_;
};

// A whole number from the environment variable `name`, or `fallback` when it is unset or empty.
inline uint64_t from_environment(const char* name, uint64_t fallback) {
  const char* text = std::getenv(name);
  return text && *text ? std::strtoull(text, nullptr, 10) : fallback;
}

}  // namespace fallens::testing
