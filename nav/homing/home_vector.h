// HomeVector: what every homing method returns.
//
// (vx, vy) is the direction the robot should move, in the *current* robot frame (x = nose,
// y = left), with a method-dependent magnitude that shrinks to 0 at the goal. rotation_rad, where
// the method estimates one, is the robot's heading now minus its heading at the goal (CCW +);
// turning by -rotation_rad restores the goal heading. confidence in [0, 1] combines how many
// correspondences support the vector and how coherent they are (each method says how).
//
// Thread-safety: plain value.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>

namespace omninav {

struct HomeVector {
  double vx = 0, vy = 0;
  std::optional<double> rotation_rad;
  double confidence = 0;
  size_t correspondences = 0;  // how many were used

  double norm() const { return std::hypot(vx, vy); }
  double direction_rad() const { return std::atan2(vy, vx); }
};

// Correspondence count at which support saturates: the paper reports homing works down to about
// 40 positive matches.
inline constexpr double kFullSupportMatches = 40.0;

inline double SupportFactor(size_t n) {
  return std::min(1.0, static_cast<double>(n) / kFullSupportMatches);
}

}  // namespace omninav
