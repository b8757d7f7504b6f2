// Waypoint score (paper Eq. 3): the entropy of the bearing distribution of the positive matches.
//   p_i = share of matches in bearing bin i (256 bins over the full circle),
//   S = -sum p_i ln p_i,   maximum ln 256 = 5.545.
// A place is acceptable as a waypoint if S >= 0.8 ln 256 = 4.436 and it has at least 40 positive
// matches (the paper: homing works down to about 40). Note S <= ln n for n matches, so passing
// the entropy threshold needs at least 85 well-spread matches.
//
// Thread-safety: pure function; any thread.
#pragma once

#include <span>
#include <string>
#include <vector>

namespace omninav {

struct WaypointScoreOptions {
  int bins = 256;
  double threshold_fraction = 0.8;  // of ln(bins)
  size_t min_matches = 40;
};

struct WaypointScore {
  double entropy = 0;      // nats
  double max_entropy = 0;  // ln(bins)
  double threshold = 0;    // threshold_fraction * max_entropy
  size_t matches = 0;
  std::vector<int> histogram;  // bins counts; bin 0 starts at bearing -pi, bins grow CCW
  bool acceptable = false;
  std::string reason;  // why not acceptable, else ""
};

// Bearings in radians (any range; wrapped). Non-finite bearings are ignored and not counted.
WaypointScore ScoreWaypoint(std::span<const double> bearings_rad,
                            const WaypointScoreOptions& options = {});

// Bin of a bearing for `bins` bins over (-pi, pi].
int BearingBin(double bearing_rad, int bins);

}  // namespace omninav
