// SplitMix64: a small, well-mixed random generator whose output is fixed by its seed on every
// platform and library version (std:: distributions are not), for everything seeded in the sim.
//
// Thread-safety: plain value; one per user.
#pragma once

#include <cstdint>

namespace omninav::sim {

struct Rng {
  uint64_t s;
  uint64_t next() {
    uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  double range(double lo, double hi) { return lo + (hi - lo) * uniform(); }
};

}  // namespace omninav::sim
