// Angle helpers shared by vision and homing. Angles are radians.
//
// Thread-safety: pure functions.
#pragma once

#include <cmath>

namespace omninav {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;

// Wraps to (-pi, pi].
inline double WrapPi(double a) {
  if (!std::isfinite(a)) return 0.0;
  a = std::fmod(a, kTwoPi);
  if (a > kPi) a -= kTwoPi;
  if (a <= -kPi) a += kTwoPi;
  return a;
}

inline double DegFromRad(double r) {
  return r * 180.0 / kPi;
}
inline double RadFromDeg(double d) {
  return d * kPi / 180.0;
}

}  // namespace omninav
