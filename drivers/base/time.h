// Time values. All timestamps are CLOCK_MONOTONIC (or the simulated clock's) nanoseconds.
#pragma once

#include <chrono>
#include <cstdint>

namespace omninav {

using Duration = std::chrono::nanoseconds;
// A point on the monotonic (or simulated) time line, in ns since an arbitrary origin.
using Timestamp = std::chrono::nanoseconds;

constexpr double ToSeconds(Duration d) {
  return std::chrono::duration<double>(d).count();
}
constexpr Duration FromSeconds(double s) {
  return std::chrono::duration_cast<Duration>(std::chrono::duration<double>(s));
}
constexpr double ToMillis(Duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

}  // namespace omninav
