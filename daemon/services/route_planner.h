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

// The lost robot's route (Effect::kPlanRoute with node kNoNode): to `to` from the node nearest
// the map pose guess `from_pose`, with a first leg to that node (start_node), then along the
// graph's edges. The robot drives the route on odometry; a node whose homing fails on it is
// passed on odometry (sm::Params, the recovery route), so a bare node near the robot costs a
// few seconds. Why not straight to the nearest well-seen node, as before session 14: in the
// apartment at night the lost robot stood on the bare bedroom node 15 and was sent to node 6,
// 2.6 m away beyond the bedroom wall, in a straight line; contour following round the wall
// never found the door, and three targets were lost. The edges go through the doors.
sm::Route PlanRouteFromPose(uint32_t request_id, const sm::Pose2& from_pose, uint32_t to,
                            std::span<const NodeView> nodes, std::span<const EdgeView> edges);

// The answer to a kPlanRoute effect: PlanRoute, or PlanRouteFromPose when its node is kNoNode.
sm::Route AnswerPlanRequest(const sm::Effect& e, std::span<const NodeView> nodes,
                            std::span<const EdgeView> edges);

}  // namespace omninav::services
