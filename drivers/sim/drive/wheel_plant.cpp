#include "drivers/sim/drive/wheel_plant.h"

#include <algorithm>
#include <cmath>

namespace omninav::sim {

WheelPlant::WheelPlant(const WheelPlantOptions& o)
    : o_(o), position_(o.initial_position_counts), rng_(o.seed) {
  accel_ = decel_ = o.max_accel_counts_per_s2;
}

void WheelPlant::command(double target, double accel, double decel) {
  const double limit = o_.max_accel_counts_per_s2;
  target_ = std::isfinite(target) ? target : 0.0;
  accel_ = (accel > 0 && accel < limit) ? accel : limit;
  decel_ = (decel > 0 && decel < limit) ? decel : limit;
}

void WheelPlant::advance(Duration dt_ns) {
  double dt = ToSeconds(dt_ns);
  if (dt <= 0) return;
  const double start = position_;
  // Piecewise: each segment has constant acceleration and ends at the target, at zero speed (a
  // change from decelerating to accelerating) or at the end of the interval.
  for (int guard = 0; guard < 4 && dt > 0; ++guard) {
    const double diff = target_ - velocity_;
    if (diff == 0.0) {
      position_ += velocity_ * dt;
      dt = 0;
      break;
    }
    const bool speeding_up = velocity_ == 0.0 || (velocity_ > 0) == (diff > 0);
    const double rate = speeding_up ? accel_ : decel_;
    const double dir = diff > 0 ? 1.0 : -1.0;
    double seg = std::abs(diff) / rate;
    if (!speeding_up && (target_ > 0) != (velocity_ > 0) && target_ != 0.0)
      seg = std::abs(velocity_) / rate;  // stop at zero first, then speed up the other way
    seg = std::min(seg, dt);
    position_ += velocity_ * seg + 0.5 * dir * rate * seg * seg;
    velocity_ += dir * rate * seg;
    if (std::abs(target_ - velocity_) < 1e-9) velocity_ = target_;
    if (std::abs(velocity_) < 1e-9) velocity_ = 0.0;
    dt -= seg;
  }
  if (dt > 0) position_ += velocity_ * dt;
  ground_ += (position_ - start) * (1.0 - o_.slip_fraction);
}

void WheelPlant::settle_at_counter(double counts) {
  const double moved = counts + origin_ - position_;
  position_ += moved;
  ground_ += moved * (1.0 - o_.slip_fraction);
  velocity_ = target_ = 0.0;
}

int32_t WheelPlant::position_counts() {
  double p = position_ - origin_;
  if (o_.encoder_noise_counts > 0) p += o_.encoder_noise_counts * noise_(rng_);
  const int64_t q = static_cast<int64_t>(std::floor(p));
  return static_cast<int32_t>(static_cast<uint32_t>(static_cast<uint64_t>(q)));
}

int32_t WheelPlant::velocity_counts_per_s() const {
  const double v = std::round(velocity_);
  return static_cast<int32_t>(std::clamp(v, -2147483648.0, 2147483647.0));
}

}  // namespace omninav::sim
