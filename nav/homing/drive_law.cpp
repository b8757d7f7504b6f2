#include "nav/homing/drive_law.h"

#include <algorithm>
#include <cmath>

namespace omninav {

Status DriveLawOptions::Validate() const {
  if (!(k_alpha < 0)) return Status::Invalid("drive law: k_alpha must be < 0");
  if (!(k_omega_per_s > 0)) return Status::Invalid("drive law: k_omega_per_s must be > 0");
  if (!(speed_gain_mps > 0) || !(max_speed_mps > 0) || !(max_angular_radps > 0))
    return Status::Invalid("drive law: gains and limits must be > 0");
  return Status::Ok();
}

Result<DriveCommand> DriveLaw(double vx, double vy, const DriveLawOptions& options) {
  if (Status s = options.Validate(); !s.ok()) return s;
  if (!std::isfinite(vx) || !std::isfinite(vy))
    return Status::Invalid("drive law: home vector is not finite");
  DriveCommand cmd;
  const double norm = std::hypot(vx, vy);
  if (norm == 0.0) return cmd;  // at the goal: stand still (atan2(0, 0) would be an arbitrary 0)
  cmd.alpha_rad = std::atan2(vy, vx);
  const double a2 = cmd.alpha_rad * cmd.alpha_rad;
  cmd.v_mps = std::min(options.max_speed_mps,
                       std::exp(options.k_alpha * a2) * norm * options.speed_gain_mps);
  cmd.omega_radps = std::clamp(options.k_omega_per_s * cmd.alpha_rad, -options.max_angular_radps,
                               options.max_angular_radps);
  return cmd;
}

}  // namespace omninav
