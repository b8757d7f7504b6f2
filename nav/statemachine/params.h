// Params: every tunable of the navigation state machine, with units in the names. The daemon
// fills it from the [navigation] section of the TOML config and calls Validate() at start-up.
//
// Thread-safety: plain value; read-only after start-up.
#pragma once

#include "drivers/base/status.h"
#include "nav/obstacle/path_queries.h"

namespace omninav::sm {

struct Params {
  // Motion limits, applied to every command the machine produces.
  double max_speed_mps = 0.4;
  double max_turn_radps = 1.0;
  double max_accel_mps2 = 0.8;  // speed-up limit; stopping is never limited
  double max_turn_accel_radps2 = 3.0;
  double max_step_dt_s = 0.5;  // longer gaps between steps count as this for timers

  // Freshness of the inputs (age at `now`).
  double odom_timeout_s = 0.25;
  double motor_timeout_s = 0.25;
  double camera_timeout_s = 0.6;
  double obstacle_timeout_s = 0.6;

  // ALIGNMENT: turn in place to the leg's departure heading.
  double align_tolerance_rad = 0.05;
  int align_hold_cycles = 3;
  double align_gain_per_s = 2.0;       // w = gain * heading error
  double align_min_turn_radps = 0.05;  // below this the drives' dead band would stall the turn
  double align_timeout_s = 20.0;       // then go on to GENERAL_POSITIONING anyway (logged)

  // GENERAL_POSITIONING: odometry heading-to-target.
  double gp_heading_gain_per_s = 1.5;   // w = gain * bearing to the target
  double gp_distance_gain_per_s = 0.8;  // v <= gain * distance (slows down at the target)
  double gp_turn_in_place_rad = 0.8;    // bearing beyond this: v = 0, turn first
  double gp_arrival_bound_m = 0.25;     // odometry this close to the target -> homing
  int gp_switch_min_matches = 40;       // ... or this many positive matches to the target node
  double gp_switch_min_ratio = 0.3;     //     with at least this matching ratio
  double gp_match_switch_max_distance_m = 1.5;  // and odometry says we are this close
  double gp_leg_timeout_s = 180.0;              // no arrival by then: homing failure path
  double gp_no_progress_timeout_s = 45.0;       // ... nor without coming gp_progress_m nearer
  double gp_progress_m = 0.2;

  // Obstacles (the local grid constrains the trajectory).
  double robot_radius_m = 0.25;
  double corridor_margin_m = 0.05;  // corridor half width = radius + margin
  double obstacle_lookahead_m = 1.5;
  double obstacle_stop_distance_m = 0.35;  // centre-to-obstacle along the path: v = 0
  double obstacle_slow_distance_m = 1.2;   // ... v scaled down linearly below this
  double avoid_trigger_distance_m = 0.75;  // obstacle this close along the path: avoidance
  double gp_gap_steer_radps = 0.4;         // ... unless bending the arc by up to this frees it
  // A taught edge was driven when it was taught: what blocks it later is most often someone
  // walking by. General positioning stands and looks this long before it goes round (0: at
  // once). Contour following a walker's outline led the robot metres off the edge (apartment
  // roam, seed 5: into the room beside the corridor, where it lost its node).
  double avoid_wait_s = 2.0;
  double contour_follow_timeout_s = 6.0;  // the paper's bounded contour following
  // ... left earlier, after contour_leave_min_s, once the straight path to the target is free
  // for the trigger distance + contour_leave_margin_m (Stepper::TargetDirectionClear), as the Bug
  // algorithms leave the boundary. Session 9: with it off, apartment seeds 1-5 reached 45 of 70
  // targets (seed 5: 10 of 30, the robot following people's outlines into the wrong rooms), with
  // it on 66 of 70; it costs contacts (the office 1 -> 3: the robot leaves a person's outline
  // sooner and passes closer).
  bool contour_leave_when_clear = true;
  // ... and given up once it has led the robot this far from the straight line from where the
  // approach began to the target; the next round goes the other way. A taught edge runs along
  // free floor, and going round a person needs half a metre: further off, the contour is a
  // wall's, and followed on it led the robot through a door beside the edge into a room where
  // it lost its node (apartment roam, seed 5: timeouts at targets 90 and 13/21 of two runs).
  // 0: no leash. Not on the first leg of a route from a pose guess (the lost robot's), nor on
  // an approach that began farther than this from its leg's edge (a route replanned from where
  // the robot stood): those lines are no taught edge (Stepper::OffTheLeash,
  // Stepper::ApproachOnTaughtEdge).
  double contour_leash_m = 0.7;
  // A round that begins near or beyond the leash (back from the other way round, blocked again)
  // may lead this much farther off than where it began before it is given up too, but never
  // farther than contour_leash_m + this from the line (the allowance must not grow round by
  // round).
  double contour_leash_slack_m = 0.15;
  double contour_leave_min_s = 1.0;
  double contour_leave_margin_m = 0.3;
  obstacle::ContourParams contour;

  // POSE_STABILIZATION: visual homing with the paper's Eq. 4.
  double eq4_k_alpha = -2.0;       // k_alpha < 0: v = e^{k_alpha alpha^2} |u|
  double eq4_K_alpha_per_s = 1.2;  // w = K_alpha alpha
  double homing_speed_gain = 0.5;  // |u| (homing vector norm) -> m/s
  double homing_max_speed_mps = 0.2;
  double homing_done_enter_error = 0.05;  // error below this: settled (wheels held) ...
  // ... but a goal (not a node passed through) settles at once only below refine_error, and
  // below enter only after homing on for refine_s: Eq. 4 slows with the error, so the robot
  // reaches enter on the side it came from, and where the node's landmarks are far the error
  // there is centimetres (apartment roam, seed 5: the corridor's nodes 16 and 17 stopped 3.5 and
  // 5.7 cm short on average, toward where the robot came from). 0: off.
  double homing_done_refine_error = 0;
  double homing_done_refine_s = 4.0;
  double homing_done_exit_error = 0.10;  // ... until it rises above this (hysteresis)
  int homing_done_hold_cycles = 10;      // settled this many cycles: done ...
  // ... and over this many camera frames: one frame's homing vector is held for several control
  // cycles, and a single noisy frame under the threshold is no evidence of arrival (seen in the
  // roam: settled on one frame 10.6 cm off the node, with per-frame noise of ~5 cm).
  int homing_done_hold_frames = 3;
  // Settling is decided on the mean error of the last this many frames, not on one frame's: at
  // the goal one frame's error scatters by +-0.01-0.02 about its trend, and with the hysteresis
  // (exit well above enter) one low frame latched the settle. Apartment roam, seed 5, target 3:
  // errors 0.028, 0.027, then one frame 0.003 (below refine_error), settled 6.9 cm short; the
  // frames after it were 0.014 and 0.030. 1: the current frame alone.
  int homing_done_average_frames = 3;
  // true: that mean is the norm of the frames' mean home vector (each turned into the odometry
  // frame by the heading it was seen at), not the mean of their norms. A norm is never below
  // zero, so noise raises the mean of norms by about its own size wherever the robot stands,
  // while noise in the vectors averages out. Apartment roam, session 17, seed 1, target 35: at
  // the poor bedroom node 14 (20 matches at teaching) the robot stood within 6 cm of it and
  // turned 3438 degrees in 160 s; the mean of three norms was never low enough to settle and the
  // target timed out 1.9 cm off. With true that target was reached (4.8 cm off), but over 200
  // targets (session 18, apartment seed 1) the mean vector also settled where the view is noisy
  // and the robot was not there: 8 arrivals more than 5 cm off (2 with false), p95 4.8 cm (3.2),
  // and one stop 12.2 cm off node 13. Being conservative is what makes the mean of norms
  // precise, so it stays the default; node 14 needs more frames, not a kinder estimate.
  bool homing_done_average_vectors = false;
  // Eq. 4's speed is proportional to the error, so near the goal it crawls (0.6 mm/s per 0.001
  // of error with the roam's gain): the refinement's bounded time then covers a centimetre or
  // two, and real drives have a dead band there. Below this the forward speed is raised to it
  // (still scaled by e^{k_alpha alpha^2}, so a vector pointing sideways still turns first).
  // 0: Eq. 4 as the paper has it.
  double homing_min_speed_mps = 0;
  // Homing that settles where odometry disagrees is a false equilibrium of the image error, not
  // arrival: the rendered fields (omninav-bench homing) have such sinks 1-1.5 m from a node, e.g.
  // beside a box or a near wall, and a run was reported reached 1.6 m off the node (its
  // odometry, 2.2 m since the last pin, said 1.6 m). With trusted odometry, settling farther
  // than this bound (+ the fraction per metre travelled since the pin, for drift) from the
  // node is refused: general positioning drives on odometry to within gp_arrival_bound_m
  // (visual switch off), then homing starts again there; a second refusal is a homing failure.
  double homing_odometry_check_m = 0.5;
  double homing_odometry_check_per_m = 0.1;
  // A node's pin takes the heading homing measured there (the panoramas' rotation) unless it
  // disagrees with the map heading by more than this: then the view is the likelier one to be
  // wrong (a corridor's few, symmetric features: a final alignment was seen 56 deg off), and the
  // map heading is kept. Localization from 0.8 m off a node left the map heading 18-25 deg off.
  double pin_heading_max_correction_rad = 0.6;
  int homing_min_matches = 20;  // fewer positive matches count as "lost"
  // Arrival at a stop (not at a node the route passes) is certified only on a view that sees
  // the node about as well as its own place did: at least homing_done_reference_fraction of
  // VisualInput::node_reference_matches, capped at homing_done_min_matches and never below
  // homing_min_matches (unknown reference: that floor).
  // A weaker view still steers. Why: the apartment's node 16 (53 matches at teaching) was
  // reported reached 18 cm off on 13 matches, while the bare node 15 gives only 13-17 at its
  // own place and must be certifiable on them.
  int homing_done_min_matches = 20;
  double homing_done_reference_fraction = 0.8;
  // Arrival at a stop on a weak view, confirmed by odometry. Where the stop's view has stayed
  // below homing_min_matches for homing_fail_timeout_s (the moment homing would fail), the stop
  // is taken as reached if all of these hold: the view kept at least
  // homing_weak_view_min_matches; the mean error of its last frames is within
  // homing_done_exit_error; trusted odometry puts the robot within homing_weak_view_odometry_m
  // of the node. Then it aligns on the odometry heading. The map pose is not pinned (the view
  // did not measure it), so odometry's trust keeps running down. A log event says so.
  // Why: the apartment's bare bedroom node 15 gives 32 matches at its place by day, but 8-10 at
  // night with the robot within a centimetre of it. Homing failed, nothing was recognised
  // there, and lost recovery cost that target and the next two (seed 1, targets 28-30).
  // 0: off, homing fails there.
  int homing_weak_view_min_matches = 0;
  double homing_weak_view_odometry_m = 0.15;
  // Settling on the mean of many frames where one frame's noise stays above the threshold. At
  // a stop, once POSE_STABILIZATION has run homing_plateau_after_s without settling, the stop
  // is also settled when, over the newest homing_plateau_frames frames, every one certifiable:
  // the mean of their errors is within homing_done_exit_error and the norm of their mean home
  // vector (each turned into the odometry frame) within homing_done_enter_error. Then it holds
  // and aligns as after any settle, and odometry's check still applies.
  // Why: at the apartment's bare bedroom node 15 (17 matches at teaching) the frames' errors
  // scatter 0.001-0.12 with the robot 1-4 cm off the node, their home vectors point every way,
  // so the mean of three norms stayed at 0.03-0.04, above the roam's enter threshold 0.02: the
  // robot spun on the spot and the target timed out 0.7 cm off (session 20's trace of seed 1,
  // target 76). Over ten frames the mean vector's noise is a third of one frame's, and the
  // mean of norms bounds how noisy the view is allowed to be. The delay keeps it out of the
  // normal arrivals: replayed on the trace of 77 targets, after 20 s it would have settled only
  // within 5.6 cm of a node (node 15), with no delay it would have settled 7.5 cm off node 7.
  // 0: off (homing_done_average_vectors is the always-on form, and was less precise). At every
  // node (session 20) it reached node 15's timeouts, but a plateau settle stopped 13.4 cm off
  // node 6 (97 matches: its error is small for its displacement) and apartment seed 2 went from
  // 200/200 to 195/200; hence the bound below. The roam mission and etc/omninav-sim.toml use
  // 20 s; off by default here and on the robot (etc/omninav.toml) until a robot has tried it.
  double homing_plateau_after_s = 0;
  int homing_plateau_frames = 10;
  // ... and only at a node seen weakly at its own place: its reference view
  // (VisualInput::node_reference_matches) known and below this many positive matches, the
  // paper's 40-match floor for a waypoint (0: at any node). Why: the rule exists for views too
  // weak for one frame's error to fall to the threshold; at a well-seen node a frame's error
  // does fall there, and a plateau settle there measures a real displacement too coarsely (the
  // 13.4 cm miss at node 6, 97 matches). Of session 20's apartment plateau settles, the 37 at
  // nodes 13, 14 and 15 (17-22 matches) ended 0.6-7.1 cm off (median 2.0), the four at node 6
  // 3.6-13.4 cm.
  int homing_plateau_max_reference_matches = 40;
  double homing_fail_timeout_s = 5.0;  // lost this long (or camera stale this long): failure
  double homing_timeout_s = 60.0;      // not converged by then: failure
  // Held by the grid this long in all (something where the home vector points): failure.
  // Homing does not go round, relocalizing and replanning can. Office roam, session 12: homing
  // onto a node beyond a wall from 2.2 m, the home vector into the wall beside the door, stood
  // 60 s twice.
  double homing_held_timeout_s = 15.0;
  // A node the route only passes through needs homing only to re-anchor odometry, not to
  // stop on it precisely: a looser convergence, and no final heading.
  double waypoint_done_enter_error = 0.06;
  double waypoint_done_exit_error = 0.12;
  double final_heading_tolerance_rad = 0.03;
  double final_align_gain_per_s = 1.5;
  int final_align_hold_cycles = 5;
  bool stabilize_at_start = true;  // home onto the route's start node before the first edge

  // LOCALIZING and planning.
  double localize_timeout_s = 10.0;
  double plan_timeout_s = 5.0;
  int relocalize_max_attempts = 3;        // homing/localization failures per goal before giving up
  double relocalize_retry_delay_s = 1.5;  // a failed localization is asked again on a new view
  // Localization failed every attempt, on a mission, with a map pose guess from odometry: drive
  // on that guess to the node nearest it and on along the graph's edges (the planner's route
  // from a pose), passing on odometry the nodes whose homing fails; this many times per goal
  // before giving up (see RunLocalizing). 0: give up at once.
  int lost_recovery_max_attempts = 2;
  // Odometry is trusted this far (travelled since homing or localization last pinned the map
  // pose): a pass-through node whose homing fails is passed on odometry and the next one homes;
  // a failed localization replans from the last node instead of giving up.
  double odometry_trust_distance_m = 6.0;  // 0: never (always relocalize)
  bool resume_goal_after_fault = true;     // ResetFault resumes the goal (see below)
  // A motor fault may leave the wheels' last motion unmeasured: after a bus-off the master
  // re-finds the drives with NMT reset (their counters restart, odometry re-bases) and the
  // travel until they stopped on their own (consumer heartbeat timeout) is not seen. Entering
  // FAULT counts this much travel against odometry_trust_distance_m. If odometry is still
  // trusted at the reset, the interrupted leg resumes from the odometry map pose (the next
  // node's homing re-anchors it); otherwise the robot relocalizes and replans.
  double fault_untracked_travel_m = 0.3;
  // A localization refused as ambiguous (r_second / r_best > 0.7) whose two best candidates are
  // graph neighbours, on a mission: home (POSE_STABILIZATION) to the best candidate, then
  // localize again there. Only that second localization, passing the ratio test, accepts a node;
  // the homing itself never sets the robot's node or map pose.
  bool confirm_ambiguous_by_homing = true;
  // A localization names the node the view matches best, and the robot may stand well away
  // from it (the start homing brings it there), so it is no measure of the pose. But an answer
  // farther than this (+ homing_odometry_check_per_m per metre since the pin) from where trusted
  // odometry puts the robot is likelier a view through a doorway than a robot that jumped:
  // seen in the apartment roam, node 10 accepted 2.7 m away, and the robot, pinned there, drove
  // off into the wrong room. On a mission such an answer is confirmed like an ambiguous one
  // (home to the node, localize again there); the map pose is kept if homing fails.
  // 1.0 m, not 1.5 m (sessions 14-22): in the apartment roam, seed 2, node 10 was accepted from
  // the corridor through a bedroom door 1.59 m from odometry, inside 1.5 m + drift, and the
  // pinned pose was 1.7 m wrong for two targets. Right answers in the session-22 roams (1000
  // targets) were at most 1.1 m from odometry, and one disputed wrongly costs only a second
  // localization at the node its start homing drives to anyway.
  double localize_odometry_check_m = 1.0;

  // Stereo head pan follows the commanded motion.
  double pan_lookahead_s = 1.0;
  double pan_max_rad = 1.2;
  // ... and, driving at pan_sweep_min_speed_mps or more, sweeps +-pan_sweep_rad about that
  // direction over pan_sweep_period_s. The head's view is +-33 deg; every contact the robot
  // caused in the session-12 roams (7 in 600 targets) was with someone 44-78 deg off the
  // heading, standing or walking alongside at 0.22-0.40 m/s, who had never been in the grid.
  // With the sweep the grid sees +-58 deg within a period (its memory is 2-7 s) and the front
  // +-8 deg at every moment. 0: off, the default: measured, it did not help. With +-0.44 rad the
  // roams (0f470dd, seed 2, 100 targets) had 3 and 3 robot-caused contacts in the office and
  // hall, with it off 1 and 0 (same binary otherwise): people walking at the robot from -27 to
  // 19 deg were missed while the head was swept the other way.
  double pan_sweep_rad = 0.0;
  double pan_sweep_period_s = 2.0;
  double pan_sweep_min_speed_mps = 0.2;
  // Look before driving off: in GENERAL_POSITIONING and OBSTACLE_AVOIDANCE the robot starts to
  // move forward (from below look_start_speed_mps) only once the newest stereo frame looked
  // within this of where the arc goes (the head's pan target for it); until then it holds v at 0
  // and points the head there. Why: after a turn in place the head had looked toward the turn,
  // the grid held nothing ahead, and the robot drove into a person who had walked up beside it
  // (apartment roam, seed 5, t = 4447.9 s). <= 0: off.
  double look_before_start_rad = 0.17;
  double look_start_speed_mps = 0.03;
  // ... and before that, when an approach starts in GENERAL_POSITIONING (not when contour
  // following hands back to it), frames no older than look_sides_max_age_s must have looked to
  // both sides, look_sides_rad off the heading (within look_before_start_rad;
  // right first; the robot stands meanwhile), so the grid knows what stands beside the body it
  // is about to sweep. Why: in two roams of session 18
  // (apartment seed 1 at t = 2995.3 s, hall seed 1 at 638.5 s) a walker walked through the
  // standing robot from behind and stopped beside it, 70-74 deg off the heading, outside the
  // +-45 deg view, and the robot drove off and clipped them: the only robot-caused contacts of
  // the first 50-60 targets. With 0.8 rad the +-45 deg view reaches +-91 deg. Only frames taken
  // in this phase count: a look taken while homing (its pan follows Eq. 4's turns) is older than
  // the stop. Suspected in the hall, seed 1, t = 2232.1 s: the robot drove off 1.1 s after
  // homing and touched a person at -58 deg whom the grid had never held. 0: off.
  double look_sides_rad = 0.8;
  double look_sides_max_age_s = 2.0;
  // Near field, as a collision monitor's slow-down zone: in GENERAL_POSITIONING the forward
  // speed is also scaled by the nearest occupied cell within
  // +-near_sector_half_angle_rad of the heading (range from the robot's centre): 0 at
  // near_stop_range_m, full at near_slow_range_m. Why: the arc corridor's law only looks inside
  // the corridor, so a person standing just beside it, 0.5 m away, let the robot creep on at
  // 0.06-0.24 m/s, and a step sideways put them in front of it (five of the ten robot-caused
  // contacts of session 14's roams, -33..30 deg). A jamb of a 0.8 m door passed in the middle is
  // 0.62 m away at 40 deg: slowed (to 57 %), not stopped. Inside this sector anything nearer than
  // near_stop_range_m is also inside the corridor, where the corridor's law stops the robot on a
  // straight path anyway: the near field adds the slow band, and the stop on arcs curving away.
  // Not in OBSTACLE_AVOIDANCE: contour following keeps the outline 0.5 m beside it and has its
  // own front sector (ContourParams::front_stop_m); scaled twice it crept at 8 mm/s into a
  // contour it headed into. <= 0 half angle: off.
  double near_sector_half_angle_rad = 0.70;
  double near_stop_range_m = 0.45;
  double near_slow_range_m = 0.75;
  // Beside the robot, as a collision monitor's speed-limit zone for people: in
  // GENERAL_POSITIONING, while a *moving* cell (obstacle::GridParams::moving_window_s: occupied
  // where the floor was seen a moment before) lies within +-side_limit_half_angle_rad of the
  // heading and nearer than side_limit_range_m (from the robot's centre), the forward speed is
  // at most side_limit_speed_mps. Why: the robot-caused contacts of the 200-target roams
  // (sessions 19-23: 5 in 1200 targets) were all in general positioning at 0.12-0.40 m/s, with a
  // person 45-74 deg off the heading, outside the near sector, who stepped into the robot's side.
  // Session 21 tried the limit on every occupied cell: door jambs and walls beside the path
  // slowed the robot too, and the apartment lost 3 of 141 targets. On moving cells only it does
  // not act without people (apartment, 6 targets, no people: the same run as with it off) and
  // held the robot 0.8 % of the time with four walkers (seed 3, 16 targets, session 24). Nothing
  // is in the robot's way there, so it only drives slower, never stops. <= 0 speed: off.
  double side_limit_half_angle_rad = 1.57;
  double side_limit_range_m = 0.9;
  double side_limit_speed_mps = 0.2;
  // ... and the limit stays on for side_limit_hold_s after a moving cell was last within
  // side_limit_range_m anywhere round the robot (the newest grid frame that held one). Why: the
  // grid forgets what leaves the head's view within seconds, and someone who was beside the robot
  // a moment ago may be there still, unseen. The one robot-caused contact with a person in session
  // 24's 800 targets (apartment seed 1, t = 9201.8 s): a walker 0.5 m away at 65 deg, in the grid
  // with 8 moving cells, while the robot aligned; 6 s later, contour following having handed back,
  // the robot drove at 0.39 m/s into them at 59 deg, with none of their cells left. 0: off.
  double side_limit_hold_s = 6.0;

  // Teleoperation.
  double drive_max_duration_s = 30.0;

  double corridor_half_width_m() const { return robot_radius_m + corridor_margin_m; }
  // Checks ranges and orderings; the message names the offending field.
  Status Validate() const;
};

}  // namespace omninav::sm
