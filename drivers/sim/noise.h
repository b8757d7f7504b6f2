// Seeded sensor noise shared by the simulated cameras: a fixed table of Gaussian samples read at a
// per-frame offset derived from the seed, so adding noise costs one table read per byte and the
// same seed gives the same bytes.
//
// Thread-safety: pure functions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace omninav::sim {

// 2^20 Gaussian samples with standard deviation 16 (clamped to int8).
std::vector<int8_t> GaussianTable();
// Adds noise of `stddev_dn` to `n` bytes (saturating); no-op when stddev_dn <= 0.
void AddNoise(const std::vector<int8_t>& table, uint64_t seed, double stddev_dn, uint8_t* data,
              size_t n);

}  // namespace omninav::sim
