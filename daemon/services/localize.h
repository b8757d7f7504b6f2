// Localize: which taught node the robot is at, from the current panorama alone (the paper's
// localization by matching ratio): every node is matched (Observe), nodes with fewer than
// min_positive_matches count as 0, and the best is accepted when r_second / r_best <= 0.7.
//
// Thread-safety: pure; any thread but the control thread (it matches against every node).
#pragma once

#include <span>

#include "daemon/services/node_view.h"
#include "nav/statemachine/inputs.h"
#include "nav/vision/feature_set.h"

namespace omninav::services {

struct LocalizeOptions {
  int min_positive_matches = 20;
  double max_ratio_second_to_best = 0.7;
};

// The answer to the state machine's Effect::kLocalize `request_id`. Not accepted (no node) when
// no node has enough matches; not accepted (candidates listed) when the best is ambiguous, with
// best_two_adjacent set when one of `edges` joins the two best candidates.
sm::LocalizationInput LocalizeView(uint32_t request_id, const FeatureSet& current,
                                   std::span<const NodeView> nodes,
                                   std::span<const EdgeView> edges = {},
                                   const LocalizeOptions& options = {});

}  // namespace omninav::services
