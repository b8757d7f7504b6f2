// Pose2: a planar pose (x, y, heading) used by the obstacle grid queries and the state machine.
//
// Angles are counter-clockwise from the x axis; a robot-frame angle is counter-clockwise from
// the nose (architecture.md conventions). Thread-safety: plain value.
#pragma once

#include <cmath>

namespace omninav::obstacle {

struct Pose2 {
  double x_m = 0;
  double y_m = 0;
  double theta_rad = 0;
};

// Wraps an angle into (-pi, pi].
inline double WrapAngle(double a) {
  a = std::remainder(a, 2.0 * M_PI);
  if (a <= -M_PI) a += 2.0 * M_PI;
  return a;
}

// a ⊕ b: b expressed in a's frame, returned in a's parent frame.
inline Pose2 Compose(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.theta_rad), s = std::sin(a.theta_rad);
  return {a.x_m + c * b.x_m - s * b.y_m, a.y_m + s * b.x_m + c * b.y_m,
          WrapAngle(a.theta_rad + b.theta_rad)};
}

// a⁻¹: the transform that maps a's parent frame into a's frame.
inline Pose2 Inverse(const Pose2& a) {
  const double c = std::cos(a.theta_rad), s = std::sin(a.theta_rad);
  return {-c * a.x_m - s * a.y_m, s * a.x_m - c * a.y_m, WrapAngle(-a.theta_rad)};
}

}  // namespace omninav::obstacle
