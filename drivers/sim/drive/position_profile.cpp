#include "drivers/sim/drive/position_profile.h"

#include <algorithm>
#include <cmath>

namespace omninav::sim {
namespace {
constexpr Duration kSubStep = std::chrono::milliseconds(1);
// Closer than this (counts) at a speed a single sub-step of deceleration removes, the position
// loop holds the target exactly: a real drive's position controller settles the last fraction of
// a count the same way.
constexpr double kSettleCounts = 0.5;
}  // namespace

bool AdvanceToPosition(WheelPlant& plant, double target, const ProfileLimits& l,
                       double physical_accel, Duration dt) {
  auto rate = [&](double r) { return (r > 0 && r < physical_accel) ? r : physical_accel; };
  const double accel = rate(l.accel_counts_per_s2);
  const double decel = rate(l.decel_counts_per_s2);
  const double vmax = std::max(0.0, l.velocity_counts_per_s);
  bool settled = false;
  while (dt > Duration{0}) {
    const Duration h = std::min(dt, kSubStep);
    dt -= h;
    const double hs = ToSeconds(h);
    const double d = target - plant.counter_position();
    const double v = plant.velocity();
    if (std::abs(d) <= kSettleCounts && std::abs(v) <= decel * hs) {
      plant.settle_at_counter(target);
      settled = true;
      continue;
    }
    // The fastest speed from which the deceleration still stops on the target, capped at the
    // profile velocity; the plant ramps towards it with the profile's rates.
    const double dir = d > 0 ? 1.0 : -1.0;
    const double v_cmd = dir * std::min(vmax, std::sqrt(2.0 * decel * std::abs(d)));
    plant.command(v_cmd, accel, decel);
    plant.advance(h);
    const double after = target - plant.counter_position();
    settled = false;
    // Crossed the target at a crawl: hold it instead of hunting around it.
    if ((after > 0) != (d > 0) && std::abs(plant.velocity()) <= 2.0 * decel * hs) {
      plant.settle_at_counter(target);
      settled = true;
    }
  }
  return settled;
}

}  // namespace omninav::sim
