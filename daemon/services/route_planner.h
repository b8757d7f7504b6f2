// PlanRoute: Dijkstra over the taught graph (edges undirected, cost = straight-line distance
// between the nodes' map poses), as the state machine's Route: one leg per edge, the last leg
// aligned to the goal's stored heading.
//
// Thread-safety: pure; any thread but the control thread (it allocates).
#pragma once

#include <span>

#include "daemon/services/node_view.h"
#include "nav/statemachine/effects.h"
#include "nav/statemachine/inputs.h"

namespace omninav::services {

// The answer to Effect::kPlanRoute `request_id`; found = false when either node is unknown, no
// path exists, or it has more than sm::kMaxRouteLegs legs.
sm::Route PlanRoute(uint32_t request_id, uint32_t from, uint32_t to,
                    std::span<const NodeView> nodes, std::span<const EdgeView> edges);

// The lost robot's route (Effect::kPlanRoute with node kNoNode): to `to` from the node chosen
// near the map pose guess `from_pose`, with a first leg to that node (start_node), which the
// robot drives on odometry and homes at. The chosen node is the nearest of the well-seen ones,
// those with at least half the map's median feature count: a lost robot is usually lost because
// it stands near a bare place, and homing onto that place's node fails again.
sm::Route PlanRouteFromPose(uint32_t request_id, const sm::Pose2& from_pose, uint32_t to,
                            std::span<const NodeView> nodes, std::span<const EdgeView> edges);

// The answer to a kPlanRoute effect: PlanRoute, or PlanRouteFromPose when its node is kNoNode.
sm::Route AnswerPlanRequest(const sm::Effect& e, std::span<const NodeView> nodes,
                            std::span<const EdgeView> edges);

}  // namespace omninav::services
