// RobotPlant: the simulated robot's body — a differential drive integrated at a fixed step, with
// wheel acceleration limits, optional slip and encoder noise, and collision detection against the
// world's walls and boxes and the people.
//
// Inputs are per-wheel angular velocity set-points (rad/s, positive drives the robot forward), as a
// CiA 402 drive in profile-velocity mode would apply them; outputs are per-wheel shaft positions
// (rad) and encoder counts, as the drives' position-actual values report them, and the true pose.
//
// Kinematics per step dt (wheel speeds w_l, w_r after the acceleration limit, radius r, track b):
//   v = r (w_r + w_l) / 2,  omega = r (w_r - w_l) / b,
// integrated exactly along the arc (constant v, omega over the step). With slip s, the ground
// velocities are the wheel velocities times (1 - s_i), s_i drawn per step and wheel from the seed.
//
// Collisions: the robot is a disc of robot_radius_m. A step that would bring it into contact (or
// deeper into an existing contact, e.g. a person walking into it) is not taken: the robot stays,
// its wheels stop (a stalled motor: velocities reset to 0, shafts do not turn) and the contact is
// counted once per episode. It never passes through anything.
//
// Thread-safety: none; one owner (the simulation stepper) calls everything.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "drivers/sim/pose2d.h"
#include "drivers/sim/rng.h"
#include "drivers/sim/scene.h"
#include "drivers/sim/world.h"

namespace omninav::sim {

struct PlantOptions {
  double wheel_radius_m = 0.08;
  double track_m = 0.40;         // distance between the wheels' contact points
  double robot_radius_m = 0.25;  // collision disc
  int encoder_counts_per_turn = 4096;
  double max_wheel_accel_radps2 = 25.0;  // per wheel
  double max_wheel_speed_radps = 20.0;   // set-points are clamped to this
  double step_s = 0.002;                 // fixed integration step
  double slip_mean = 0.0;                // fraction of wheel speed lost to slip (0 = none)
  double slip_stddev = 0.0;              // per-step, per-wheel variation of the slip
  uint64_t seed = 1;
};

enum class Wheel { kLeft = 0, kRight = 1 };

struct Collision {
  double time_s = 0;
  Pose2D pose;       // where the robot stopped
  std::string what;  // "wall 12", "box 3", "person 1"
};

class RobotPlant {
 public:
  RobotPlant(const World& world, PlantOptions options, Pose2D start);

  // Set-point of one wheel (rad/s); clamped to +-max_wheel_speed_radps.
  void SetWheelVelocity(Wheel wheel, double radps);
  double commanded_velocity(Wheel wheel) const { return cmd_[Index(wheel)]; }
  double WheelVelocity(Wheel wheel) const { return vel_[Index(wheel)]; }  // rad/s, actual
  double WheelPosition(Wheel wheel) const { return pos_[Index(wheel)]; }  // rad, shaft angle
  // Encoder counts of the shaft angle (floor), noise-free: quantisation is the encoder's error.
  int64_t EncoderCounts(Wheel wheel) const;

  // People positions for collision checks from now on (their motion is the caller's: PeopleSim).
  void SetPeople(const std::vector<PersonState>& people) { people_ = people; }

  // Advances one fixed step.
  void Step();
  // Advances by whole steps covering `seconds` (rounded to the nearest step count).
  void Advance(double seconds);

  const Pose2D& pose() const { return pose_; }
  double time_s() const { return static_cast<double>(steps_) * opt_.step_s; }
  // Body velocities of the last step (ground truth).
  double linear_velocity_mps() const { return v_; }
  double angular_velocity_radps() const { return w_; }

  bool in_contact() const { return in_contact_; }
  int collision_count() const { return static_cast<int>(collisions_.size()); }
  const std::vector<Collision>& collisions() const { return collisions_; }

  // Signed clearance of a robot disc at p: distance to the nearest obstacle minus the radius
  // (negative = overlapping); `what` names the nearest obstacle.
  double ClearanceAt(Vec2 p, std::string* what = nullptr) const;

  const PlantOptions& options() const { return opt_; }

 private:
  static size_t Index(Wheel w) { return static_cast<size_t>(w); }

  const World& world_;
  PlantOptions opt_;
  Pose2D pose_;
  double cmd_[2] = {0, 0}, vel_[2] = {0, 0}, pos_[2] = {0, 0};
  double v_ = 0, w_ = 0;
  int64_t steps_ = 0;
  bool in_contact_ = false;
  std::vector<Collision> collisions_;
  std::vector<PersonState> people_;
  Rng rng_;
};

}  // namespace omninav::sim
