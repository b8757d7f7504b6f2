#include "drivers/sim/noise.h"

#include <algorithm>
#include <cmath>

namespace omninav::sim {
namespace {
constexpr size_t kTableBits = 20;
constexpr size_t kTableMask = (size_t{1} << kTableBits) - 1;

uint64_t Mix(uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
}  // namespace

std::vector<int8_t> GaussianTable() {
  std::vector<int8_t> t(kTableMask + 1);
  uint64_t s = 12345;
  for (size_t i = 0; i < t.size(); i += 2) {
    // Box-Muller from two uniforms in (0, 1].
    const double u1 = (static_cast<double>(Mix(s++) >> 11) + 1.0) * (1.0 / 9007199254740992.0);
    const double u2 = static_cast<double>(Mix(s++) >> 11) * (1.0 / 9007199254740992.0);
    const double r = std::sqrt(-2.0 * std::log(u1)) * 16.0;
    t[i] = static_cast<int8_t>(
        std::clamp(std::lround(r * std::cos(6.283185307179586 * u2)), -127L, 127L));
    t[i + 1] = static_cast<int8_t>(
        std::clamp(std::lround(r * std::sin(6.283185307179586 * u2)), -127L, 127L));
  }
  return t;
}

void AddNoise(const std::vector<int8_t>& table, uint64_t seed, double stddev_dn, uint8_t* data,
              size_t n) {
  if (stddev_dn <= 0) return;
  const int scale = static_cast<int>(std::lround(stddev_dn * 16.0));  // table stddev is 16
  // Contiguous runs of the table from a seeded offset, restarting at a new seeded offset every
  // 64 KiB so a frame does not reuse one long run; the inner loop vectorises.
  constexpr size_t kRun = 65536;
  uint64_t s = seed;
  for (size_t start = 0; start < n; start += kRun) {
    const size_t len = std::min(kRun, n - start);
    const size_t off = static_cast<size_t>(Mix(s++)) & (kTableMask - kRun);
    const int8_t* t = table.data() + off;
    uint8_t* d = data + start;
    for (size_t i = 0; i < len; ++i) {
      const int v = d[i] + ((t[i] * scale) >> 8);
      d[i] = static_cast<uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
    }
  }
}

}  // namespace omninav::sim
