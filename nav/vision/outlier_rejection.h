// Geometric outlier rejection for matches between two panoramas, and the correspondences that
// homing consumes.
//
// Model: one rotation plus bounded parallax. A robot that turned by theta (CCW) sees every
// landmark's bearing decrease by theta; a robot that also moved sees each bearing shifted further
// by its parallax, which grows with displacement / range. In the range where homing runs (within
// a few metres of the goal, walls 1-6 m away) parallax stays mostly below ~45 deg, while wrong
// matches (repeated texture, a different picture) are spread uniformly over the circle. So the
// bearing differences of true matches cluster around -theta within a window, outliers do not.
// Why not an 8-point / essential-matrix RANSAC: with a planar robot and bearings near the horizon
// the 3-D epipolar constraint is degenerate, and in 2-D any two rays intersect, so only the
// rotation (plus cheirality) is observable from a minimal sample; the scale change adds one
// more independent check.
//
// The rotation is the mode of the bearing differences (densest window a quarter of the inlier
// window wide), the inliers all matches within max_bearing_residual_rad of it. The 1-parameter
// search is exhaustive (every match's bearing difference is a candidate), so it is deterministic
// and exact where RANSAC would sample; n matches cost O(n^2) comparisons, well
// under a millisecond for the few hundred matches a panorama gives. Scale consistency: a true
// match whose SIFT size changed by more than 2^max_abs_log2_scale_ratio is implausible at homing
// distances (it would mean the range changed that much), and octave confusions beyond that are
// the typical SIFT mismatch.
//
// Thread-safety: pure functions; any thread.
#pragma once

#include <string>
#include <vector>

#include "nav/vision/angles.h"
#include "nav/vision/feature_set.h"
#include "nav/vision/matcher.h"

namespace omninav {

struct RejectionOptions {
  double max_bearing_residual_rad = RadFromDeg(45.0);
  double max_abs_log2_scale_ratio = 2.0;
  int min_inliers = 3;  // fewer consensus matches than this: reject all (no reliable rotation)
};

struct RejectionResult {
  std::vector<FeatureMatch> inliers;  // the positive matches
  double rotation_rad = 0;  // robot heading now minus at the reference (CCW +), from the inliers
  size_t candidates = 0;    // matches that entered
  std::string reason;       // why `inliers` is empty, else ""
};

// Never fails: no matches or no consensus give an empty `inliers` with the reason.
RejectionResult RejectOutliers(const FeatureSet& current, const FeatureSet& reference,
                               const std::vector<FeatureMatch>& matches,
                               const RejectionOptions& options = {});

// A positive match as homing sees it: bearings in each view's own robot frame.
struct Correspondence {
  double bearing_rad = 0, ref_bearing_rad = 0;      // current, reference (goal)
  double scale = 0, ref_scale = 0;                  // SIFT sizes
  double elevation_rad = 0, ref_elevation_rad = 0;  // for range estimates
  int octave = 0, ref_octave = 0;
};

std::vector<Correspondence> MakeCorrespondences(const FeatureSet& current,
                                                const FeatureSet& reference,
                                                const std::vector<FeatureMatch>& matches);

}  // namespace omninav
