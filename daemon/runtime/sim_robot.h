// SimRobot: the simulated robot's drive train for omninavd's simulation mode — the real CiA 402
// master (drivers/motor) talking over an in-process CAN bus to two simulated drives
// (drivers/sim/drive), whose wheel plants drive the robot body (drivers/sim/robot_plant) in the
// world. All of it advances in lockstep with the SimClock, stepped by the control thread, so a
// run is reproducible.
//
// Per CAN tick (1 ms): master.step, drives.step, frames delivered; then the drives' wheel
// velocities become the body plant's wheel set-points and the plant advances one tick.
//
// With [can] head_node_id != 0 the stereo pan head is a third simulated drive (profile position
// mode) on the same bus: CommandPan() takes the state machine's pan_target_rad, head() is the
// head as the master measures it (0x6064 latched at SYNC) — the angle the stereo renderer must
// render at and the obstacle grid must register through.
//
// Thread-safety: control thread only (it is a MotionBackend).
#pragma once

#include <memory>

#include "daemon/config/config.h"
#include "daemon/runtime/motion.h"
#include "drivers/base/clock.h"
#include "drivers/can/in_process_bus.h"
#include "drivers/motor/diff_drive_master.h"
#include "drivers/sim/drive/can_lockstep.h"
#include "drivers/sim/drive/sim_drive.h"
#include "drivers/sim/robot_plant.h"
#include "drivers/sim/world.h"

namespace omninav {

motor::DiffDriveOptions MasterOptionsFromConfig(const CanConfig& can, double control_rate_hz);

class SimRobot final : public MotionBackend {
 public:
  // `world` must outlive the robot. Starts the master (bring-up happens as time advances).
  static Result<std::unique_ptr<SimRobot>> Create(SimClock& clock, const Config& config,
                                                  const sim::World& world);

  void Advance(Timestamp t) override;
  sm::OdometryInput odometry() const override;
  sm::MotorInput motor() const override;
  void Command(double v_mps, double w_radps, Timestamp now) override;
  void Shutdown(Timestamp now) override;
  TruthSample truth() const override;

  // The stereo pan head (no-ops / !present without one). Control thread, like the rest.
  void CommandPan(double pan_rad, Timestamp now) override;
  motor::PanHeadState head() const { return master_.head_state(); }

  const motor::DiffDriveMaster& master() const { return master_; }

 private:
  SimRobot(SimClock& clock, const Config& config, const sim::World& world);
  void Tick();

  SimClock& clock_;
  motor::DiffDriveOptions mo_;
  can::InProcessCanNetwork net_;
  std::unique_ptr<can::CanBus> master_bus_, left_bus_, right_bus_;
  sim::SimDrive left_, right_;
  std::unique_ptr<can::CanBus> head_bus_;
  std::unique_ptr<sim::SimDrive> head_;  // when the config names a head
  motor::DiffDriveMaster master_;
  sim::RobotPlant plant_;
  sim::CanLockstep lockstep_;
  double left_radps_ = 0, right_radps_ = 0;
  Timestamp command_time_{0};
  bool have_pan_ = false;
  double pan_rad_ = 0;
  Timestamp pan_time_{0};
};

}  // namespace omninav
