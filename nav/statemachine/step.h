// Step: the navigation state machine, a pure function of (state, inputs, now, params).
//
// READY/STOPPED --StartMapping--> MAPPING (AddNode -> Effect kStoreNode, connected to the
//   previous node; StopMapping -> READY)
// READY/STOPPED --Localize--> LOCALIZING (Effect kLocalize; accepted node -> READY, candidates
//   logged otherwise; on a mission, an ambiguous answer whose two best candidates are graph
//   neighbours homes onto the best one (NAVIGATING/POSE_STABILIZATION, State::confirm_node) and
//   localizes again there: only an answer passing the ratio test accepts a node)
// READY/STOPPED --Goto--> [LOCALIZING if the robot's node is unknown] -> NAVIGATING/PLANNING
//   (Effect kPlanRoute; Command kRoute answers) -> [POSE_STABILIZATION on the start node] ->
//   per leg: ALIGNMENT -> GENERAL_POSITIONING <-> OBSTACLE_AVOIDANCE (bounded contour following)
//   -> POSE_STABILIZATION (Eq. 4 homing, hysteresis, final heading) -> next leg ... -> READY
//   (goal_reached). Homing failure -> LOCALIZING -> PLANNING again (relocalize and replan).
// any --Stop--> STOPPED; any --motor fault--> FAULT (ResetFault -> READY, or, if a goal was
//   interrupted: the interrupted leg again while odometry is trusted, counting
//   Params::fault_untracked_travel_m against it; else LOCALIZING -> PLANNING). Both: wheels zero.
// Stale odometry / motor status, a stale camera while homing, a stale obstacle grid while
// driving by odometry: wheels zero, State::hold says why, timers of the phase do not run.
//
// No allocation, no syscalls, no locks: the daemon's control thread calls Step once per cycle.
//
// Thread-safety: pure; any thread (in the daemon, the control thread only).
#pragma once

#include "drivers/base/time.h"
#include "nav/statemachine/effects.h"
#include "nav/statemachine/inputs.h"
#include "nav/statemachine/params.h"
#include "nav/statemachine/state.h"

namespace omninav::sm {

struct StepOutput {
  State state;
  WheelCommand wheels;        // to the motor driver (already limited; zero whenever held)
  double pan_target_rad = 0;  // stereo head pan target, from the commanded motion
  bool side_limited = false;  // the forward speed was capped by Params::side_limit_* this cycle
  Effects effects;
};

StepOutput Step(const State& state, const Inputs& inputs, Timestamp now, const Params& params);

// The robot's map pose per the state's correction (valid when state.map_pose_known).
Pose2 MapPose(const State& state, const Pose2& odom_pose);

}  // namespace omninav::sm
