#include "daemon/runtime/sim_robot.h"

#include <cmath>

#include "daemon/runtime/drive_inputs.h"

namespace omninav {
namespace {
constexpr Duration kCanTick = std::chrono::milliseconds(1);

sim::SimDriveOptions DriveOptions(uint8_t node, const Config& c) {
  sim::SimDriveOptions o;
  o.node_id = node;
  o.plant.seed = c.sim.seed * 7919 + node;
  return o;
}

sim::PlantOptions PlantFromConfig(const Config& c) {
  sim::PlantOptions p;
  p.wheel_radius_m = c.can.wheel_radius_m;
  p.track_m = c.can.track_width_m;
  p.encoder_counts_per_turn = static_cast<int>(c.can.counts_per_rev);
  p.max_wheel_speed_radps = c.can.max_wheel_speed_mps / c.can.wheel_radius_m;
  p.step_s = ToSeconds(kCanTick);
  p.seed = c.sim.seed;
  return p;
}
}  // namespace

motor::DiffDriveOptions MasterOptionsFromConfig(const CanConfig& can, double control_rate_hz) {
  (void)control_rate_hz;
  motor::DiffDriveOptions o;
  o.master_node_id = static_cast<uint8_t>(can.master_node_id);
  o.left_node_id = static_cast<uint8_t>(can.left_node_id);
  o.right_node_id = static_cast<uint8_t>(can.right_node_id);
  o.geometry.wheel_radius_m = can.wheel_radius_m;
  o.geometry.track_m = can.track_width_m;
  o.geometry.counts_per_rev = static_cast<int32_t>(can.counts_per_rev);
  o.geometry.invert_left = can.left_inverted;
  o.geometry.invert_right = can.right_inverted;
  o.cycle = std::chrono::milliseconds(can.sync_period_ms);
  o.master_heartbeat = std::chrono::milliseconds(can.heartbeat_period_ms);
  o.drive_consumer_timeout_ms = static_cast<uint16_t>(can.drive_heartbeat_timeout_ms);
  o.command_timeout = std::chrono::milliseconds(can.cmd_timeout_ms);
  o.drive_heartbeat_ms = static_cast<uint16_t>(can.drive_heartbeat_period_ms);
  o.drive_heartbeat_timeout = std::chrono::milliseconds(can.drive_lost_timeout_ms);
  o.odometry_timeout = std::chrono::milliseconds(can.odometry_timeout_ms);
  o.sdo_timeout = std::chrono::milliseconds(can.sdo_timeout_ms);
  o.boot_timeout = std::chrono::milliseconds(can.boot_timeout_ms);
  o.start_timeout = std::chrono::milliseconds(can.start_timeout_ms);
  o.max_wheel_speed_radps = can.max_wheel_speed_mps / can.wheel_radius_m;
  o.geometry.max_wheel_speed_radps =
      std::max(o.geometry.max_wheel_speed_radps, 1.5 * o.max_wheel_speed_radps);
  o.accel_radps2 = can.accel_mps2 / can.wheel_radius_m;
  o.decel_radps2 = o.accel_radps2;
  o.quick_stop_decel_radps2 = 3.0 * o.accel_radps2;
  o.head.node_id = static_cast<uint8_t>(can.head_node_id);  // 0: no head
  return o;
}

SimRobot::SimRobot(SimClock& clock, const Config& config, const sim::World& world)
    : clock_(clock),
      mo_(MasterOptionsFromConfig(config.can, config.daemon.control_rate_hz)),
      net_(clock),
      master_bus_(net_.connect("master", motor::DiffDriveMaster::Filters(mo_))),
      left_bus_(net_.connect("left")),
      right_bus_(net_.connect("right")),
      left_(*left_bus_, DriveOptions(mo_.left_node_id, config), clock.now()),
      right_(*right_bus_, DriveOptions(mo_.right_node_id, config), clock.now()),
      master_(*master_bus_, mo_),
      plant_(world, PlantFromConfig(config), world.start),
      lockstep_(clock, kCanTick) {
  lockstep_.add(master_);
  lockstep_.add(left_);
  lockstep_.add(right_);
  if (mo_.head.present()) {
    sim::SimDriveOptions ho = DriveOptions(mo_.head.node_id, config);
    ho.profile_velocity = false;
    ho.profile_position = true;
    head_bus_ = net_.connect("head");
    head_ = std::make_unique<sim::SimDrive>(*head_bus_, ho, clock.now());
    lockstep_.add(*head_);
  }
}

Result<std::unique_ptr<SimRobot>> SimRobot::Create(SimClock& clock, const Config& config,
                                                   const sim::World& world) {
  std::unique_ptr<SimRobot> r(new SimRobot(clock, config, world));
  if (Status s = r->mo_.Validate(); !s.ok()) return s;
  if (Status s = r->master_.start(); !s.ok()) return s;
  return r;
}

void SimRobot::Tick() {
  master_.set_wheel_velocities(left_radps_, right_radps_, command_time_);
  if (have_pan_) master_.set_pan_target(pan_rad_, pan_time_);
  lockstep_.tick();
  // The drives' wheel speeds (forward positive) are the body's wheel set-points.
  const auto& g = mo_.geometry;
  const double l = (g.invert_left ? -1.0 : 1.0) * g.counts_to_rad(left_.plant().velocity());
  const double r = (g.invert_right ? -1.0 : 1.0) * g.counts_to_rad(right_.plant().velocity());
  plant_.SetWheelVelocity(sim::Wheel::kLeft, l);
  plant_.SetWheelVelocity(sim::Wheel::kRight, r);
  plant_.Step();
}

void SimRobot::Advance(Timestamp t) {
  while (clock_.now() + kCanTick <= t) Tick();
}

sm::OdometryInput SimRobot::odometry() const {
  return ToOdometryInput(master_.odometry());
}

sm::MotorInput SimRobot::motor() const {
  return ToMotorInput(master_.state());
}

void SimRobot::Command(double v_mps, double w_radps, Timestamp now) {
  const WheelSpeeds w = TwistToWheels(mo_.geometry, v_mps, w_radps);
  left_radps_ = w.left_radps;
  right_radps_ = w.right_radps;
  command_time_ = now;
}

void SimRobot::CommandPan(double pan_rad, Timestamp now) {
  have_pan_ = true;
  pan_rad_ = pan_rad;
  pan_time_ = now;
}

void SimRobot::Shutdown(Timestamp now) {
  master_.shutdown(now);
  for (int i = 0; i < 2000 && !master_.shut_down(); ++i) Tick();
}

TruthSample SimRobot::truth() const {
  TruthSample t;
  t.valid = true;
  t.x_m = plant_.pose().x_m;
  t.y_m = plant_.pose().y_m;
  t.theta_rad = plant_.pose().heading_rad;
  t.collisions = plant_.collision_count();
  return t;
}

}  // namespace omninav
