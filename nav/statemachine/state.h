// State: everything the navigation state machine remembers between steps. Owned by the control
// thread; the daemon publishes a copy through Latest<State> for `omninav status`.
//
// Thread-safety: plain value (trivially copyable, fixed size, no pointers).
#pragma once

#include <cstdint>
#include <type_traits>

#include "drivers/base/time.h"
#include "nav/statemachine/inputs.h"
#include "nav/statemachine/modes.h"

namespace omninav::sm {

// The most frames Params::homing_done_average_frames and Params::homing_plateau_frames may
// average (the ring in State).
inline constexpr int kMaxHomingAverageFrames = 16;

struct WheelCommand {
  double v_mps = 0;
  double w_radps = 0;
};

struct State {
  Mode mode = Mode::kReady;
  Phase phase = Phase::kNone;
  Reason reason = Reason::kNone;  // latched: why the last transition happened
  Reason hold = Reason::kNone;    // this cycle: why the wheels are held (kNone when free)
  bool started = false;           // false before the first step
  Timestamp last_step{0};
  Timestamp mode_since{0};
  Timestamp phase_since{0};
  uint64_t steps = 0;
  uint32_t next_request_id = 1;

  // Where the robot is: map pose = Compose(map_from_odom, odometry pose).
  uint32_t current_node = kNoNode;  // last node reached, localized at or stored
  bool map_pose_known = false;
  Pose2 map_from_odom;
  double odom_since_pin_m = 0;  // travelled since the map pose was last pinned to a node
  // The node the last pin's localization recognised (kNoNode after any other pin): the robot
  // was put on it from wherever near it the robot stood, so odometry since then says nothing
  // about where homing onto that node should settle.
  uint32_t localized_node = kNoNode;
  // A homing or localization failure with trusted odometry: the node the robot last stood at
  // and the map pose kept from odometry (the replan starts there, without start stabilization).
  uint32_t fallback_node = kNoNode;
  bool skip_start_homing = false;
  bool rehome_goal = false;  // ... or, when it failed at the goal, home onto the goal again

  // MAPPING
  uint32_t previous_node = kNoNode;  // the new node connects to this one
  double odom_since_node_m = 0;      // path driven since the previous node was stored
  uint32_t pending_store_request = 0;

  // LOCALIZING
  uint32_t pending_localize_request = 0;
  double localize_elapsed_s = 0;
  double localize_retry_in_s = 0;  // no request pending: ask again after this long

  // Goal and route (NAVIGATING)
  bool has_goal = false;
  uint32_t goal_node = kNoNode;
  uint32_t pending_plan_request = 0;
  double plan_elapsed_s = 0;
  int relocalize_attempts = 0;
  int lost_recoveries = 0;         // drives on odometry to a node near the pose guess (this goal)
  bool on_recovery_route = false;  // the route from a pose guess, until a node pins the map pose
  uint32_t fault_goal_node = kNoNode;  // goal interrupted by a fault (resumed on reset)
  Phase fault_phase = Phase::kNone;    // ... and the phase it interrupted
  // NAVIGATING/POSE_STABILIZATION onto an ambiguous localization's best candidate, to localize
  // again there (Params::confirm_ambiguous_by_homing); kNoNode otherwise. Not the robot's node.
  uint32_t confirm_node = kNoNode;
  // A localization accepted this node where trusted odometry disagreed: the robot homes to it
  // (confirm_node) and a second localization naming it is believed (Params::
  // localize_odometry_check_m). kNoNode otherwise; cleared when a node pins the map pose.
  uint32_t disputed_node = kNoNode;
  // The target whose homing settled where odometry disagreed (Params::homing_odometry_check_m):
  // its visual switch is off until the next pin, and a second such settle is a homing failure.
  uint32_t homing_refused_node = kNoNode;
  Route route;
  int leg_index = 0;  // -1: stabilizing on the route's start node

  // The approach to the current target (GENERAL_POSITIONING and OBSTACLE_AVOIDANCE together;
  // reset when another phase is entered).
  double approach_elapsed_s = 0;
  double approach_best_m = 1e300;  // nearest the robot has come to the target (map frame)
  double approach_stalled_s = 0;   // time since it last came gp_progress_m nearer
  double approach_from_x_m = 0;    // where it began (map frame): contour following keeps
  double approach_from_y_m = 0;    // within Params::contour_leash_m of the line from there

  // Phase internals (reset on every phase change)
  double phase_elapsed_s = 0;
  int hold_cycles = 0;       // ALIGNMENT / final alignment: cycles within tolerance
  bool settled = false;      // POSE_STABILIZATION hysteresis latch
  double refine_s = 0;       // ... time homed on below the enter threshold (refine_error)
  int converged_cycles = 0;  // cycles settled
  int converged_frames = 0;  // ... and camera frames (distinct visual stamps) in them
  // The last frames' homing errors and home vectors in the odometry frame (a ring;
  // Params::homing_done_average_frames) and how many this phase has seen.
  float recent_errors[kMaxHomingAverageFrames] = {};
  float recent_home_x[kMaxHomingAverageFrames] = {};
  float recent_home_y[kMaxHomingAverageFrames] = {};
  int recent_error_count = 0;
  int certified_frames =
      0;  // ... the newest of them in a row certifiable (Params::homing_plateau_*)
  Timestamp last_homing_frame{0};
  // The newest stereo frames that looked to the right and to the left (Params::look_sides_rad),
  // and the robot's odometry heading then.
  Timestamp looked_right{0}, looked_left{0};
  bool look_sides_pending = false;  // an approach began and has not yet driven off
  double looked_right_heading_rad = 0, looked_left_heading_rad = 0;
  bool final_align = false;   // POSE_STABILIZATION's final heading alignment
  bool weak_arrival = false;  // ... after arrival on a weak view (Params::homing_weak_view_*)
  int weak_frames = 0;  // homing: frames in a row below homing_min_matches, above the weak floor
  double lost_s = 0;    // homing: too few matches or camera stale, accumulated
  double held_s = 0;    // homing: held by the grid, accumulated
  int avoid_side = 0;   // OBSTACLE_AVOIDANCE: +1 obstacle kept on the left, -1 right
  double avoid_elapsed_s = 0;
  double avoid_entry_offset_m = 0;  // ... distance off the approach line when the round began
  int last_avoid_side = 0;
  Timestamp last_avoid_end{0};
  // The newest grid frame with a moving cell within Params::side_limit_range_m of the robot.
  Timestamp moving_near{0};
  double blocked_wait_s = 0;  // GENERAL_POSITIONING: stood this long before what blocks the edge
  // GENERAL_POSITIONING: blocked as far off the approach's line as a round may lead, so heading
  // back to the line (Stepper::ReturnToLeash) until within Params::contour_leash_m of it.
  bool returning_to_leash = false;

  // Teleoperation (kDrive)
  bool drive_active = false;
  WheelCommand drive;
  Timestamp drive_until{0};

  WheelCommand last_command;              // for the acceleration limit
  uint32_t vision_target_node = kNoNode;  // the node the vision thread should match against
  // What the next steps will read, so the sensor threads can skip work nobody uses (SIFT on a
  // panorama costs tens of ms, a stereo frame ~8 ms): vision_wanted while homing or while the
  // GENERAL_POSITIONING visual switch can fire (odometry within gp_match_switch_max_distance_m
  // of the target); obstacles_wanted while a navigation phase drives or is about to.
  bool vision_wanted = false;
  bool obstacles_wanted = false;
};

static_assert(std::is_trivially_copyable_v<State>);

}  // namespace omninav::sm
