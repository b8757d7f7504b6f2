// Differential-drive law (paper Eq. 4): a home vector becomes a forward speed and a turn rate.
//   alpha = atan2(vy, vx)                 heading error to the home vector (robot frame)
//   v     = exp(k_alpha alpha^2) |(vx, vy)| * speed_gain     (k_alpha < 0)
//   omega = K_alpha alpha
// The exponential fades the forward speed while the vector points sideways or behind, so the robot
// turns first instead of driving along its wheel axis (the singularity when the axis line passes
// through the target). Both outputs are clamped to the configured limits.
//
// Thread-safety: pure function; any thread.
#pragma once

#include "drivers/base/status.h"

namespace omninav {

struct DriveLawOptions {
  double k_alpha = -2.0;        // < 0: how fast speed fades with heading error
  double k_omega_per_s = 1.0;   // K_alpha (> 0), rad/s per rad of heading error
  double speed_gain_mps = 1.0;  // m/s per unit of home-vector norm
  double max_speed_mps = 0.30;
  double max_angular_radps = 1.0;
  Status Validate() const;
};

struct DriveCommand {
  double v_mps = 0;
  double omega_radps = 0;
  double alpha_rad = 0;
};

// Non-finite input or invalid options -> EINVAL (never a NaN command).
Result<DriveCommand> DriveLaw(double vx, double vy, const DriveLawOptions& options = {});

}  // namespace omninav
