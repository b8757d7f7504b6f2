// PlanRoute: Dijkstra over the taught graph (edges undirected, cost = straight-line distance
// between the nodes' map poses), as the state machine's Route: one leg per edge, the last leg
// aligned to the goal's stored heading.
//
// Thread-safety: pure; any thread but the control thread (it allocates).
#pragma once

#include <span>

#include "daemon/services/node_view.h"
#include "nav/statemachine/inputs.h"

namespace omninav::services {

// The answer to Effect::kPlanRoute `request_id`; found = false when either node is unknown, no
// path exists, or it has more than sm::kMaxRouteLegs legs.
sm::Route PlanRoute(uint32_t request_id, uint32_t from, uint32_t to,
                    std::span<const NodeView> nodes, std::span<const EdgeView> edges);

}  // namespace omninav::services
