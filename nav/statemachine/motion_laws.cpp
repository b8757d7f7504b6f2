#include "nav/statemachine/motion_laws.h"

#include <algorithm>
#include <cmath>

namespace omninav::sm {

obstacle::Twist Eq4Command(double u_x, double u_y, double k_alpha, double K_alpha_per_s,
                           double speed_gain, double min_speed_mps, double max_speed_mps,
                           double max_turn_radps) {
  const double norm = std::hypot(u_x, u_y);
  if (!(norm > 0) || !std::isfinite(norm)) return {};
  const double alpha = std::atan2(u_y, u_x);
  obstacle::Twist t;
  t.v_mps = std::min(max_speed_mps, std::exp(k_alpha * alpha * alpha) *
                                        std::max(norm * speed_gain, min_speed_mps));
  t.w_radps = std::clamp(K_alpha_per_s * alpha, -max_turn_radps, max_turn_radps);
  return t;
}

double TurnCommand(double error_rad, double gain_per_s, double min_turn_radps,
                   double max_turn_radps) {
  if (error_rad == 0 || !std::isfinite(error_rad)) return 0;
  const double w = std::clamp(gain_per_s * error_rad, -max_turn_radps, max_turn_radps);
  if (std::fabs(w) < min_turn_radps) return std::copysign(min_turn_radps, error_rad);
  return w;
}

}  // namespace omninav::sm
