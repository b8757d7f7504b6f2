// Observation: the current panorama's features matched against one node's, as the paper's vision
// step does it: ratio test + cross check (nav/vision matcher), rotation-consensus outlier
// rejection, then the IBVS home vector (nav/homing, homing.md Eq. 2) from the surviving pairs.
// ToVisualInput() turns it into the state machine's VisualInput for that node.
//
// Used by omninavd's vision thread (matching against the node the state machine targets, scoring a
// new node's view) and by the in-process `omninav-bench roam` loop.
//
// Thread-safety: pure functions; any thread (allocates: never on the control thread).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "drivers/base/time.h"
#include "nav/homing/ibvs_homing.h"
#include "nav/statemachine/inputs.h"
#include "nav/vision/feature_set.h"

namespace omninav::services {

struct Observation {
  int positive = 0;  // matches that survived the ratio test and the rotation consensus
  double ratio = 0;  // positive / node features
  std::optional<HomeVector> home;
  double rotation_rad = 0;
  std::vector<double> bearings;  // of the positive matches (current panorama), for Eq. 3
};

// Empty sets, or descriptors the matcher refuses, give an observation with no matches.
Observation Observe(const FeatureSet& current, const FeatureSet& reference);

// The state machine's view of `o` against `node`, stamped with the frame's exposure time. Without
// a home vector the observation counts as no match (homing error 1), so homing holds.
// `reference_matches`: what the node's own place gave when it was scored (0: not known).
sm::VisualInput ToVisualInput(const Observation& o, uint32_t node, Timestamp stamp,
                              int32_t reference_matches = 0);

}  // namespace omninav::services
