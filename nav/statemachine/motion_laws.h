// The control laws the state machine applies: the paper's Eq. 4 differential-drive law for the
// homing vector, and a saturated proportional turn used by ALIGNMENT and the final heading
// alignment. Allocation-free, pure.
//
// Thread-safety: pure functions; any thread.
#pragma once

#include "nav/obstacle/path_queries.h"

namespace omninav::sm {

// Eq. 4 (homing.md): alpha = atan2(u_y, u_x), v = e^{k_alpha alpha^2} |u| speed_gain,
// w = K_alpha alpha; v capped at max_speed_mps, w at max_turn_radps. k_alpha < 0 slows the
// robot while the homing vector points sideways, which avoids the singularity when the wheel
// axis passes through the goal. |u| speed_gain is raised to min_speed_mps (0: the paper's law)
// before the e^{k_alpha alpha^2} factor, so a vector to the side still turns the robot first.
// A zero vector gives a zero command.
obstacle::Twist Eq4Command(double u_x, double u_y, double k_alpha, double K_alpha_per_s,
                           double speed_gain, double min_speed_mps, double max_speed_mps,
                           double max_turn_radps);

// w = gain * error, saturated to +-max_turn_radps and raised to +-min_turn_radps (so a small
// error still turns past the drives' dead band). Zero error gives zero.
double TurnCommand(double error_rad, double gain_per_s, double min_turn_radps,
                   double max_turn_radps);

}  // namespace omninav::sm
