// Pose2D: a planar robot pose in the world frame (x east, y north, heading CCW from +x).
//
// Thread-safety: plain value.
#pragma once

namespace omninav::sim {

struct Pose2D {
  double x_m = 0;
  double y_m = 0;
  double heading_rad = 0;
};

}  // namespace omninav::sim
