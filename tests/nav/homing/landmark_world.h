// Test helper: point landmarks on the walls of a room, seen from a pose as (bearing, scale) with
// scale = size / range (a SIFT size behaves like 1/distance), giving correspondences against a
// goal pose with no vision in between.
#pragma once

#include <cmath>
#include <vector>

#include "nav/vision/angles.h"
#include "nav/vision/outlier_rejection.h"

namespace omninav::testing {

struct Landmark {
  double x, y;
};

// n landmarks evenly around the walls of a w x h room centred on the origin.
inline std::vector<Landmark> RoomLandmarks(int n, double w = 6.0, double h = 4.0) {
  std::vector<Landmark> out;
  const double perimeter = 2 * (w + h);
  for (int i = 0; i < n; ++i) {
    double s = perimeter * (i + 0.5) / n;
    if (s < w) {
      out.push_back({-w / 2 + s, -h / 2});
    } else if ((s -= w) < h) {
      out.push_back({w / 2, -h / 2 + s});
    } else if ((s -= h) < w) {
      out.push_back({w / 2 - s, h / 2});
    } else {
      s -= w;
      out.push_back({-w / 2, h / 2 - s});
    }
  }
  return out;
}

inline std::vector<Correspondence> Observe(const std::vector<Landmark>& lms, double x, double y,
                                           double heading, double gx, double gy,
                                           double goal_heading = 0.0, double size = 10.0) {
  std::vector<Correspondence> out;
  for (const Landmark& l : lms) {
    Correspondence c;
    c.bearing_rad = WrapPi(std::atan2(l.y - y, l.x - x) - heading);
    c.scale = size / std::hypot(l.x - x, l.y - y);
    c.ref_bearing_rad = WrapPi(std::atan2(l.y - gy, l.x - gx) - goal_heading);
    c.ref_scale = size / std::hypot(l.x - gx, l.y - gy);
    out.push_back(c);
  }
  return out;
}

}  // namespace omninav::testing
