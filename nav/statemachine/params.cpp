#include "nav/statemachine/params.h"

#include "nav/statemachine/state.h"

#include <cmath>
#include <string>

namespace omninav::sm {
namespace {

bool Positive(double v) {
  return std::isfinite(v) && v > 0;
}
bool NonNegative(double v) {
  return std::isfinite(v) && v >= 0;
}

}  // namespace

Status Params::Validate() const {
#define OMNI_REQUIRE(cond, field)                                                         \
  do {                                                                                    \
    if (!(cond)) return Status::Invalid(std::string("navigation.") + field + ": " #cond); \
  } while (0)
  OMNI_REQUIRE(Positive(max_speed_mps), "max_speed_mps");
  OMNI_REQUIRE(Positive(max_turn_radps), "max_turn_radps");
  OMNI_REQUIRE(Positive(max_accel_mps2), "max_accel_mps2");
  OMNI_REQUIRE(Positive(max_turn_accel_radps2), "max_turn_accel_radps2");
  OMNI_REQUIRE(Positive(max_step_dt_s), "max_step_dt_s");
  OMNI_REQUIRE(Positive(odom_timeout_s), "odom_timeout_s");
  OMNI_REQUIRE(Positive(motor_timeout_s), "motor_timeout_s");
  OMNI_REQUIRE(Positive(camera_timeout_s), "camera_timeout_s");
  OMNI_REQUIRE(Positive(obstacle_timeout_s), "obstacle_timeout_s");
  OMNI_REQUIRE(Positive(align_tolerance_rad) && align_tolerance_rad < M_PI, "align_tolerance_rad");
  OMNI_REQUIRE(align_hold_cycles >= 1, "align_hold_cycles");
  OMNI_REQUIRE(Positive(align_gain_per_s), "align_gain_per_s");
  OMNI_REQUIRE(NonNegative(align_min_turn_radps) && align_min_turn_radps <= max_turn_radps,
               "align_min_turn_radps");
  OMNI_REQUIRE(Positive(align_timeout_s), "align_timeout_s");
  OMNI_REQUIRE(Positive(gp_heading_gain_per_s), "gp_heading_gain_per_s");
  OMNI_REQUIRE(Positive(gp_distance_gain_per_s), "gp_distance_gain_per_s");
  OMNI_REQUIRE(Positive(gp_turn_in_place_rad), "gp_turn_in_place_rad");
  OMNI_REQUIRE(Positive(gp_arrival_bound_m), "gp_arrival_bound_m");
  OMNI_REQUIRE(gp_switch_min_matches >= 1, "gp_switch_min_matches");
  OMNI_REQUIRE(NonNegative(gp_switch_min_ratio) && gp_switch_min_ratio <= 1, "gp_switch_min_ratio");
  OMNI_REQUIRE(NonNegative(gp_match_switch_max_distance_m), "gp_match_switch_max_distance_m");
  OMNI_REQUIRE(Positive(gp_leg_timeout_s), "gp_leg_timeout_s");
  OMNI_REQUIRE(Positive(gp_no_progress_timeout_s), "gp_no_progress_timeout_s");
  OMNI_REQUIRE(Positive(gp_progress_m), "gp_progress_m");
  OMNI_REQUIRE(NonNegative(gp_gap_steer_radps), "gp_gap_steer_radps");
  OMNI_REQUIRE(Positive(robot_radius_m), "robot_radius_m");
  OMNI_REQUIRE(NonNegative(corridor_margin_m), "corridor_margin_m");
  OMNI_REQUIRE(Positive(obstacle_lookahead_m), "obstacle_lookahead_m");
  OMNI_REQUIRE(Positive(pin_heading_max_correction_rad) && pin_heading_max_correction_rad <= M_PI,
               "pin_heading_max_correction_rad");
  OMNI_REQUIRE(Positive(obstacle_stop_distance_m), "obstacle_stop_distance_m");
  OMNI_REQUIRE(obstacle_slow_distance_m > obstacle_stop_distance_m, "obstacle_slow_distance_m");
  OMNI_REQUIRE(avoid_trigger_distance_m > obstacle_stop_distance_m &&
                   avoid_trigger_distance_m <= obstacle_lookahead_m,
               "avoid_trigger_distance_m");
  OMNI_REQUIRE(NonNegative(avoid_wait_s), "avoid_wait_s");
  OMNI_REQUIRE(Positive(contour_follow_timeout_s), "contour_follow_timeout_s");
  OMNI_REQUIRE(NonNegative(contour_leash_m), "contour_leash_m");
  OMNI_REQUIRE(NonNegative(contour_leash_slack_m), "contour_leash_slack_m");
  OMNI_REQUIRE(NonNegative(contour_leave_min_s), "contour_leave_min_s");
  OMNI_REQUIRE(NonNegative(contour_leave_margin_m), "contour_leave_margin_m");
  OMNI_REQUIRE(Positive(contour.follow_distance_m), "contour.follow_distance_m");
  OMNI_REQUIRE(Positive(contour.speed_mps) && contour.speed_mps <= max_speed_mps,
               "contour.speed_mps");
  OMNI_REQUIRE(eq4_k_alpha < 0 && std::isfinite(eq4_k_alpha), "eq4_k_alpha");
  OMNI_REQUIRE(Positive(eq4_K_alpha_per_s), "eq4_K_alpha_per_s");
  OMNI_REQUIRE(Positive(homing_speed_gain), "homing_speed_gain");
  OMNI_REQUIRE(Positive(homing_max_speed_mps), "homing_max_speed_mps");
  OMNI_REQUIRE(Positive(homing_done_enter_error), "homing_done_enter_error");
  OMNI_REQUIRE(homing_done_exit_error > homing_done_enter_error, "homing_done_exit_error");
  OMNI_REQUIRE(
      NonNegative(homing_done_refine_error) && homing_done_refine_error <= homing_done_enter_error,
      "homing_done_refine_error");
  OMNI_REQUIRE(NonNegative(homing_done_refine_s), "homing_done_refine_s");
  OMNI_REQUIRE(NonNegative(homing_plateau_after_s), "homing_plateau_after_s");
  OMNI_REQUIRE(homing_plateau_frames >= 2 && homing_plateau_frames <= kMaxHomingAverageFrames,
               "homing_plateau_frames");
  OMNI_REQUIRE(homing_plateau_max_reference_matches >= 0, "homing_plateau_max_reference_matches");
  OMNI_REQUIRE(homing_done_hold_cycles >= 1, "homing_done_hold_cycles");
  OMNI_REQUIRE(homing_done_hold_frames >= 1, "homing_done_hold_frames");
  OMNI_REQUIRE(NonNegative(pan_sweep_rad) && pan_sweep_rad < pan_max_rad, "pan_sweep_rad");
  OMNI_REQUIRE(Positive(pan_sweep_period_s), "pan_sweep_period_s");
  OMNI_REQUIRE(NonNegative(pan_sweep_min_speed_mps), "pan_sweep_min_speed_mps");
  OMNI_REQUIRE(
      homing_done_average_frames >= 1 && homing_done_average_frames <= kMaxHomingAverageFrames,
      "homing_done_average_frames");
  OMNI_REQUIRE(NonNegative(homing_min_speed_mps) && homing_min_speed_mps <= homing_max_speed_mps,
               "homing_min_speed_mps");
  OMNI_REQUIRE(homing_min_matches >= 0, "homing_min_matches");
  OMNI_REQUIRE(homing_done_min_matches >= 0, "homing_done_min_matches");
  OMNI_REQUIRE(homing_weak_view_min_matches >= 0, "homing_weak_view_min_matches");
  OMNI_REQUIRE(homing_weak_view_odometry_m >= 0, "homing_weak_view_odometry_m");
  OMNI_REQUIRE(homing_done_reference_fraction >= 0 && homing_done_reference_fraction <= 1,
               "homing_done_reference_fraction");
  OMNI_REQUIRE(Positive(homing_fail_timeout_s), "homing_fail_timeout_s");
  OMNI_REQUIRE(Positive(homing_timeout_s), "homing_timeout_s");
  OMNI_REQUIRE(Positive(homing_held_timeout_s), "homing_held_timeout_s");
  OMNI_REQUIRE(Positive(waypoint_done_enter_error), "waypoint_done_enter_error");
  OMNI_REQUIRE(waypoint_done_exit_error > waypoint_done_enter_error, "waypoint_done_exit_error");
  OMNI_REQUIRE(Positive(final_heading_tolerance_rad), "final_heading_tolerance_rad");
  OMNI_REQUIRE(Positive(final_align_gain_per_s), "final_align_gain_per_s");
  OMNI_REQUIRE(final_align_hold_cycles >= 1, "final_align_hold_cycles");
  OMNI_REQUIRE(Positive(localize_timeout_s), "localize_timeout_s");
  OMNI_REQUIRE(Positive(plan_timeout_s), "plan_timeout_s");
  OMNI_REQUIRE(relocalize_max_attempts >= 0, "relocalize_max_attempts");
  OMNI_REQUIRE(NonNegative(relocalize_retry_delay_s), "relocalize_retry_delay_s");
  OMNI_REQUIRE(lost_recovery_max_attempts >= 0, "lost_recovery_max_attempts");
  OMNI_REQUIRE(NonNegative(odometry_trust_distance_m), "odometry_trust_distance_m");
  OMNI_REQUIRE(NonNegative(fault_untracked_travel_m), "fault_untracked_travel_m");
  OMNI_REQUIRE(Positive(localize_odometry_check_m), "localize_odometry_check_m");
  OMNI_REQUIRE(Positive(pan_lookahead_s), "pan_lookahead_s");
  OMNI_REQUIRE(NonNegative(pan_max_rad) && pan_max_rad <= M_PI, "pan_max_rad");
  OMNI_REQUIRE(std::isfinite(look_before_start_rad) && look_before_start_rad <= M_PI,
               "look_before_start_rad");
  OMNI_REQUIRE(std::isfinite(near_sector_half_angle_rad) && near_sector_half_angle_rad <= M_PI_2,
               "near_sector_half_angle_rad");
  OMNI_REQUIRE(near_stop_range_m >= 0 && near_slow_range_m > near_stop_range_m &&
                   near_slow_range_m <= obstacle_lookahead_m,
               "near_stop_range_m / near_slow_range_m");
  OMNI_REQUIRE(NonNegative(look_start_speed_mps), "look_start_speed_mps");
  OMNI_REQUIRE(NonNegative(side_limit_half_angle_rad) && side_limit_half_angle_rad <= M_PI,
               "side_limit_half_angle_rad");
  OMNI_REQUIRE(NonNegative(side_limit_range_m) && side_limit_range_m <= obstacle_lookahead_m,
               "side_limit_range_m");
  OMNI_REQUIRE(std::isfinite(side_limit_speed_mps), "side_limit_speed_mps");
  OMNI_REQUIRE(NonNegative(side_limit_hold_s), "side_limit_hold_s");
  OMNI_REQUIRE(NonNegative(look_sides_rad) && look_sides_rad <= pan_max_rad, "look_sides_rad");
  OMNI_REQUIRE(NonNegative(look_sides_max_age_s), "look_sides_max_age_s");
  OMNI_REQUIRE(Positive(drive_max_duration_s), "drive_max_duration_s");
#undef OMNI_REQUIRE
  return Status::Ok();
}

}  // namespace omninav::sm
