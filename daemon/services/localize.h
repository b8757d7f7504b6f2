// Localize: which taught node the robot is at, from the current panorama alone (the paper's
// localization by matching ratio): every node is matched (Observe), nodes with fewer than
// min_positive_matches count as 0, and the best is accepted by nav/localization's Decide: the
// paper's r_second / r_best <= 0.7 on the ratios' Wilson bounds, never for a node under 30
// features (acceptance.h says why point ratios of small counts accepted wrong nodes).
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
  int min_node_features = 30;  // see localization::AcceptanceOptions
  double confidence_z = 1.0;
  // Two candidates stored this close are one neighbourhood to a replan, joined by an edge or not
  // (a route that passes a place twice teaches two nodes there; seen in the apartment's
  // corridor: nodes 13 and 16, 0.33 m apart, refused at 0.82-0.98 for good). Twice the
  // teaching's same-place radius (0.3 m), well inside homing's catchment of about a metre.
  double same_place_m = 0.6;
};

// The answer to the state machine's Effect::kLocalize `request_id`. Not accepted (no node) when
// no node has enough matches; not accepted (candidates listed) when the best is ambiguous, with
// best_two_adjacent set when one of `edges` joins the two best candidates or they are stored
// within `same_place_m` of each other. `ratio` is the point
// r_second / r_best (the decision used its bounds).
sm::LocalizationInput LocalizeView(uint32_t request_id, const FeatureSet& current,
                                   std::span<const NodeView> nodes,
                                   std::span<const EdgeView> edges = {},
                                   const LocalizeOptions& options = {});

}  // namespace omninav::services
