// Differential-drive odometry from wheel encoder positions latched at SYNC.
//
// Both drives sample their position actual (0x6064) at the same SYNC, so one update takes the two
// positions of one SYNC and the SYNC's time. Positions are absolute i32 encoder counts: the delta
// is taken modulo 2^32, so the counter wrapping around is invisible. A jump no wheel could make in
// the interval (at least 0.5 s at max_wheel_speed_radps: a drive rebooted and restarted from zero
// unseen, a corrupted frame) is rejected and only re-bases the wheel, it never moves the pose.
//
// Pose uncertainty follows the classic model (Siegwart & Nourbakhsh, "Introduction to Autonomous
// Mobile Robots", 5.2.4): each wheel's travel ds gets a variance k * |ds| (slip, uneven floor), and
// the pose covariance is propagated through the exact-arc update's Jacobians.
//
// Thread-safety: one thread (the CAN thread); hand Odometry values to others through Latest<>.
#pragma once

#include <array>
#include <cstdint>

#include "drivers/base/status.h"
#include "drivers/base/time.h"

namespace omninav::motor {

struct WheelGeometry {
  double wheel_radius_m = 0.1;
  double track_m = 0.5;                 // distance between the wheel contact points
  int32_t counts_per_rev = 4096;        // encoder counts per wheel revolution (after any gearbox)
  bool invert_left = false;             // true if forward motion makes this drive's counts decrease
  bool invert_right = true;             // mirrored mounting: the usual case for the right wheel
  double max_wheel_speed_radps = 30.0;  // anything faster between two updates is a glitch
  // Variance of a wheel's travel per metre travelled (m^2 / m).
  double slip_variance_m2_per_m = 1e-4;

  Status Validate() const;
  double counts_to_rad(double counts) const;
  double radps_to_counts_per_s(double radps) const;
};

struct Odometry {
  Timestamp stamp{0};  // SYNC time at which the wheel positions were latched
  double x_m = 0.0;
  double y_m = 0.0;
  double theta_rad = 0.0;  // unwrapped (accumulates turns); wrap it where a heading is wanted
  double v_mps = 0.0;      // twist over the last interval
  double omega_radps = 0.0;
  double left_wheel_rad = 0.0;  // accumulated wheel angles, forward positive
  double right_wheel_rad = 0.0;
  double left_wheel_radps = 0.0;
  double right_wheel_radps = 0.0;
  std::array<double, 9> covariance{};  // row-major over (x, y, theta)
  uint64_t updates = 0;
  uint64_t rejected_jumps = 0;
  bool valid = false;  // false until two updates have given a first twist
};

class OdometryIntegrator {
 public:
  explicit OdometryIntegrator(const WheelGeometry& geometry) : g_(geometry) {}

  // One pair of raw drive positions latched at `stamp`. Stamps must increase; an update with an
  // older or equal stamp is ignored (a duplicate or late frame).
  void update(Timestamp stamp, int32_t left_counts, int32_t right_counts);
  // Forget one wheel's last position (the drive rebooted: its counter restarted). The pose stays.
  void rebase_left() { have_left_ = false; }
  void rebase_right() { have_right_ = false; }
  // Back to the origin with zero covariance.
  void reset_pose();

  const Odometry& odometry() const { return odo_; }
  const WheelGeometry& geometry() const { return g_; }

 private:
  WheelGeometry g_;
  Odometry odo_;
  bool have_left_ = false, have_right_ = false;
  int32_t last_left_ = 0, last_right_ = 0;
  Timestamp last_stamp_{0};
  bool have_stamp_ = false;
};

}  // namespace omninav::motor
