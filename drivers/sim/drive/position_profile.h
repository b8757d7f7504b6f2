// PositionProfile: the trajectory generator of a simulated drive in CiA 402 profile position mode
// (mode 1). It moves a WheelPlant (the motor and its encoder) to a target position with a
// trapezoidal velocity profile: speed up with the profile acceleration (0x6083) to at most the
// profile velocity (0x6081), slow down with the profile deceleration (0x6084) so as to stop on
// the target, then hold it. A target that changes during a move is followed from the current
// position and speed (the "change set immediately" behaviour), reversing if need be.
//
// The generator runs in sub-steps of at most 1 ms whatever interval it is advanced by, so a drive
// stepped every 5 ms (omninav-simdrive on a slow VM) moves the same way as one stepped every 1 ms.
//
// Thread-safety: one thread (the simulated drive's).
#pragma once

#include "drivers/base/time.h"
#include "drivers/sim/drive/wheel_plant.h"

namespace omninav::sim {

struct ProfileLimits {
  double velocity_counts_per_s = 0;  // 0x6081; 0 = no motion
  double accel_counts_per_s2 = 0;    // 0x6083; 0 = the plant's physical limit
  double decel_counts_per_s2 = 0;    // 0x6084; 0 = the plant's physical limit
};

// Moves `plant` towards `target_counts` (on the drive's counter, as 0x6064 reports it) for `dt`.
// Returns true when the axis stands on the target (it is then held there exactly).
bool AdvanceToPosition(WheelPlant& plant, double target_counts, const ProfileLimits& limits,
                       double physical_accel_counts_per_s2, Duration dt);

}  // namespace omninav::sim
