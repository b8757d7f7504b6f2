#include "drivers/sim/robot_plant.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace omninav::sim {
namespace {

// Standard normal from two uniforms (Box-Muller); deterministic for the plant's Rng.
double Gaussian(Rng& rng) {
  const double u1 = rng.uniform() + 1e-300, u2 = rng.uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * kPi * u2);
}

constexpr double kContactReleaseM = 0.01;

}  // namespace

RobotPlant::RobotPlant(const World& world, PlantOptions options, Pose2D start)
    : world_(world), opt_(options), pose_(start), rng_{options.seed * 0x9E3779B97F4A7C15ull + 7} {}

void RobotPlant::SetWheelVelocity(Wheel wheel, double radps) {
  cmd_[Index(wheel)] = std::clamp(radps, -opt_.max_wheel_speed_radps, opt_.max_wheel_speed_radps);
}

int64_t RobotPlant::EncoderCounts(Wheel wheel) const {
  return static_cast<int64_t>(
      std::floor(pos_[Index(wheel)] / (2 * kPi) * opt_.encoder_counts_per_turn));
}

double RobotPlant::ClearanceAt(Vec2 p, std::string* what) const {
  double best = std::numeric_limits<double>::max();
  auto take = [&](double d, const char* kind, size_t i) {
    if (d < best) {
      best = d;
      if (what) *what = std::string(kind) + " " + std::to_string(i);
    }
  };
  for (size_t i = 0; i < world_.walls.size(); ++i)
    take(PointSegmentDistance(p, world_.walls[i].from, world_.walls[i].to), "wall", i);
  for (size_t i = 0; i < world_.boxes.size(); ++i)
    take(PointBoxDistance(p, world_.boxes[i].shape), "box", i);
  for (size_t i = 0; i < people_.size(); ++i)
    take(Norm(p - people_[i].position) - world_.people.radius_m, "person",
         static_cast<size_t>(people_[i].id));
  return best - opt_.robot_radius_m;
}

void RobotPlant::Step() {
  const double dt = opt_.step_s;
  const double dv_max = opt_.max_wheel_accel_radps2 * dt;
  // Each wheel ramps at the acceleration limit until it reaches its set-point, possibly within
  // the step; `avg` is the exact mean speed over the step, so shaft angles and (without slip) the
  // true heading agree exactly.
  double next_vel[2], avg[2];
  for (int i = 0; i < 2; ++i) {
    const double dv = std::clamp(cmd_[i] - vel_[i], -dv_max, dv_max);
    next_vel[i] = vel_[i] + dv;
    const double ramp_s =
        opt_.max_wheel_accel_radps2 > 0 ? std::abs(dv) / opt_.max_wheel_accel_radps2 : 0.0;
    avg[i] = (vel_[i] * ramp_s + 0.5 * dv * ramp_s + next_vel[i] * (dt - ramp_s)) / dt;
  }
  // Ground speed of each wheel after slip.
  double ground[2];
  for (int i = 0; i < 2; ++i) {
    double slip = opt_.slip_mean;
    if (opt_.slip_stddev > 0) slip += opt_.slip_stddev * Gaussian(rng_);
    ground[i] = avg[i] * opt_.wheel_radius_m * (1.0 - std::clamp(slip, 0.0, 1.0));
  }
  const double v = 0.5 * (ground[1] + ground[0]);
  const double w = (ground[1] - ground[0]) / opt_.track_m;
  // Exact arc for constant v, omega over the step.
  Pose2D next = pose_;
  const double th = pose_.heading_rad, dth = w * dt;
  if (std::abs(dth) < 1e-9) {
    next.x_m += v * dt * std::cos(th + 0.5 * dth);
    next.y_m += v * dt * std::sin(th + 0.5 * dth);
  } else {
    next.x_m += v / w * (std::sin(th + dth) - std::sin(th));
    next.y_m -= v / w * (std::cos(th + dth) - std::cos(th));
  }
  next.heading_rad = WrapPi(th + dth);

  const Vec2 now_p{pose_.x_m, pose_.y_m}, next_p{next.x_m, next.y_m};
  std::string what;
  const double c_next = ClearanceAt(next_p, &what);
  const double c_now = ClearanceAt(now_p);
  ++steps_;
  // Blocked when the step ends in contact and does not get out of it. A pure rotation of the disc
  // does not change the clearance, so turning in place at a wall stays possible.
  const bool blocked = c_next < 0 && c_next < c_now - 1e-12;
  if (blocked || (c_now < 0 && c_next < 0 && !in_contact_)) {
    if (!in_contact_) collisions_.push_back({time_s(), pose_, what});
    in_contact_ = true;
  }
  if (blocked) {
    vel_[0] = vel_[1] = 0;  // stalled: wheels stop, shafts do not turn, the body stays put
    v_ = w_ = 0;
    return;
  }
  // The episode ends only once clear by a margin, so stalling against a wall counts once.
  if (c_next > kContactReleaseM) in_contact_ = false;
  for (int i = 0; i < 2; ++i) {
    pos_[i] += avg[i] * dt;
    vel_[i] = next_vel[i];
  }
  v_ = v;
  w_ = w;
  pose_ = next;
}

void RobotPlant::Advance(double seconds) {
  const auto n = static_cast<int64_t>(std::llround(seconds / opt_.step_s));
  for (int64_t i = 0; i < n; ++i) Step();
}

}  // namespace omninav::sim
