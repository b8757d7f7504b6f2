#include "nav/homing/waypoint_score.h"

#include <cmath>
#include <cstdio>

#include "nav/vision/angles.h"

namespace omninav {

int BearingBin(double bearing_rad, int bins) {
  const double t = (WrapPi(bearing_rad) + kPi) / kTwoPi;  // (0, 1]
  int b = static_cast<int>(std::floor(t * bins));
  if (b >= bins) b -= bins;
  if (b < 0) b = 0;
  return b;
}

WaypointScore ScoreWaypoint(std::span<const double> bearings_rad,
                            const WaypointScoreOptions& options) {
  WaypointScore s;
  const int bins = options.bins > 0 ? options.bins : 256;
  s.histogram.assign(static_cast<size_t>(bins), 0);
  s.max_entropy = std::log(static_cast<double>(bins));
  s.threshold = options.threshold_fraction * s.max_entropy;
  for (double b : bearings_rad) {
    if (!std::isfinite(b)) continue;
    ++s.histogram[static_cast<size_t>(BearingBin(b, bins))];
    ++s.matches;
  }
  if (s.matches > 0) {
    const double n = static_cast<double>(s.matches);
    for (int c : s.histogram) {
      if (c == 0) continue;
      const double p = c / n;
      s.entropy -= p * std::log(p);
    }
    if (s.entropy < 0) s.entropy = 0;  // -0.0 and rounding for a single bin
  }
  char buf[128];
  if (s.matches < options.min_matches) {
    std::snprintf(buf, sizeof buf, "%zu positive matches, need %zu", s.matches,
                  options.min_matches);
    s.reason = buf;
  } else if (s.entropy < s.threshold) {
    std::snprintf(buf, sizeof buf, "bearing entropy %.3f below %.3f", s.entropy, s.threshold);
    s.reason = buf;
  } else {
    s.acceptable = true;
  }
  return s;
}

}  // namespace omninav
