// WheelPlant: one wheel behind a simulated drive, in encoder counts.
//
// The velocity follows the drive's target through an acceleration-limited ramp (accelerating and
// decelerating rates may differ: profile acceleration 0x6083, deceleration 0x6084, quick stop
// 0x6085, all bounded by the motor's physical limit). Position is integrated exactly over each
// interval (piecewise constant acceleration), kept as a real number, and reported as whole
// encoder counts (quantised, optionally with Gaussian read noise) wrapped to i32, as a drive's
// 0x6064 is. Slip is modelled as ground travel being a fraction short of the wheel's rotation:
// the encoder sees the rotation, the robot moves by the ground travel.
//
// Thread-safety: one thread (the simulated drive's).
#pragma once

#include <cstdint>
#include <random>

#include "drivers/base/time.h"

namespace omninav::sim {

struct WheelPlantOptions {
  double max_accel_counts_per_s2 = 2.0e5;  // physical limit of motor + load
  double encoder_noise_counts = 0.0;       // std-dev of the read noise on each sample
  double slip_fraction = 0.0;              // ground travel = rotation * (1 - slip)
  double initial_position_counts = 0.0;    // where the encoder counter starts
  uint64_t seed = 1;
};

class WheelPlant {
 public:
  explicit WheelPlant(const WheelPlantOptions& o);

  // Ramp towards `target` counts/s with `accel` when speeding up and `decel` when slowing down
  // (counts/s^2; 0 or above the physical limit means the physical limit).
  void command(double target_counts_per_s, double accel, double decel);
  void advance(Duration dt);

  // Reported values (what the drive puts in 0x6064 / 0x606C).
  int32_t position_counts();
  int32_t velocity_counts_per_s() const;
  // Truth, for tests and the robot plant.
  double true_position_counts() const { return position_; }
  double velocity() const { return velocity_; }
  double target() const { return target_; }
  double ground_travel_counts() const { return ground_; }
  // The encoder's counter restarts at zero (drive reboot).
  void restart_counter() { origin_ = position_; }
  // Position on the drive's counter (what 0x6064 reports, unquantised and without noise).
  double counter_position() const { return position_ - origin_; }
  // A position loop holding the axis still at `counts` on the counter (profile position mode).
  void settle_at_counter(double counts);

 private:
  WheelPlantOptions o_;
  double position_ = 0.0;  // counts since power-on
  double origin_ = 0.0;
  double ground_ = 0.0;
  double velocity_ = 0.0;
  double target_ = 0.0;
  double accel_ = 0.0;
  double decel_ = 0.0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
};

}  // namespace omninav::sim
