// NodeView: what localization and planning need of a taught node, without owning it. The daemon's
// node catalog and the roam bench's TaughtNode list both hand out views.
//
// Thread-safety: a plain value; the features it points to must stay alive and unchanged while a
// call that was given the view runs.
#pragma once

#include <cstdint>
#include <utility>

#include "nav/statemachine/inputs.h"
#include "nav/vision/feature_set.h"

namespace omninav::services {

struct NodeView {
  uint32_t id = sm::kNoNode;
  sm::Pose2 map_pose;
  const FeatureSet* features = nullptr;  // may be null for planning
};

using EdgeView = std::pair<uint32_t, uint32_t>;  // undirected for planning

}  // namespace omninav::services
