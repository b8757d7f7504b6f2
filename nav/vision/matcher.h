// Descriptor matching between a current FeatureSet and a reference (stored) one: nearest neighbour
// in L2 with Lowe's ratio test and a cross-check (the reference feature's own nearest neighbour
// must be the same current feature). Distances come from one matrix product, so both directions
// cost one pass and the result is deterministic.
//
// Thread-safety: pure functions; any thread.
#pragma once

#include <vector>

#include "drivers/base/status.h"
#include "nav/vision/feature_set.h"

namespace omninav {

struct MatchOptions {
  // Reference SIFT-homing implementations use 0.7 - 0.8 (homing.md). 0.8 keeps more true matches;
  // the geometric rejection that follows removes what it lets through.
  double lowe_ratio = 0.8;
  bool cross_check = true;
};

struct FeatureMatch {
  int current = -1;    // index into current.features
  int reference = -1;  // index into reference.features
  float distance = 0;  // L2 descriptor distance
};

// Either set empty -> no matches (ok). Descriptor rows that do not match features, or that are not
// 128 x CV_32F -> EINVAL.
Result<std::vector<FeatureMatch>> MatchFeatures(const FeatureSet& current,
                                                const FeatureSet& reference,
                                                const MatchOptions& options = {});

// Matching ratio for localization: positive (post-rejection) matches over the reference node's
// feature count, in [0, 1]; 0 when the node has no features.
double MatchingRatio(size_t positive_matches, size_t reference_features);

}  // namespace omninav
