// A simulated robot's CAN side for tests: an in-process bus, two SimDrives (and a third, in
// profile position mode, when the options name a pan head), the DiffDriveMaster (behind a
// FaultyCanBus so tests can hurt its view of the bus), a lockstep runner on a SimClock, and a
// trace of every frame on the bus.
#pragma once

#include <memory>
#include <vector>

#include "drivers/can/faulty_bus.h"
#include "drivers/can/in_process_bus.h"
#include "drivers/motor/diff_drive_master.h"
#include "drivers/sim/drive/can_lockstep.h"
#include "drivers/sim/drive/sim_drive.h"

namespace omninav::motor::testing {

inline DiffDriveOptions TestMasterOptions() {
  DiffDriveOptions o;
  o.geometry.wheel_radius_m = 0.1;
  o.geometry.track_m = 0.5;
  o.geometry.counts_per_rev = 4096;
  o.geometry.invert_left = false;
  o.geometry.invert_right = true;
  return o;
}

// The wheels of TestMasterOptions() and a pan head on node 3.
inline DiffDriveOptions TestHeadOptions() {
  DiffDriveOptions o = TestMasterOptions();
  o.head.node_id = 3;
  return o;
}

inline sim::SimDriveOptions HeadDriveOptions() {
  sim::SimDriveOptions o;
  o.profile_velocity = false;
  o.profile_position = true;
  return o;
}

struct MotorRig {
  explicit MotorRig(DiffDriveOptions mo = TestMasterOptions(), sim::SimDriveOptions left_o = {},
                    sim::SimDriveOptions right_o = {})
      : clock(Timestamp{std::chrono::seconds(100)}),
        net(clock),
        master_endpoint(net.connect("master")),
        left_bus(net.connect("left")),
        right_bus(net.connect("right")),
        master_bus(*master_endpoint, clock),
        left(*left_bus, WithNode(left_o, mo.left_node_id), clock.now()),
        right(*right_bus, WithNode(right_o, mo.right_node_id), clock.now()),
        master(master_bus, mo),
        loop(clock, std::chrono::milliseconds(1)) {
    if (mo.head.present()) {
      head_bus = net.connect("head");
      head = std::make_unique<sim::SimDrive>(
          *head_bus, WithNode(HeadDriveOptions(), mo.head.node_id), clock.now());
    }
    net.set_tap([this](const can::CanFrameEvent& ev, const std::string&) { trace.push_back(ev); });
    loop.add(
        [this](Timestamp now) {
          if (master_alive) master.step(now);
        },
        [this] { return master_alive ? master.process_bus() : 0; });
    loop.add(left);
    loop.add(right);
    if (head) loop.add(*head);
  }

  static sim::SimDriveOptions WithNode(sim::SimDriveOptions o, uint8_t node) {
    o.node_id = node;
    return o;
  }

  // Starts the master and runs until both drives are enabled (or the limit passes).
  bool bring_up(Duration limit = std::chrono::seconds(3)) {
    if (!master.start().ok()) return false;
    const Timestamp end = clock.now() + limit;
    while (clock.now() < end) {
      master.set_wheel_velocities(0, 0, clock.now());
      loop.tick();
      if (left.power() == PowerState::kOperationEnabled &&
          right.power() == PowerState::kOperationEnabled && master.state().stop_reasons == 0)
        return true;
    }
    return false;
  }

  // Runs for `d`, commanding (left, right) rad/s every tick.
  void drive(double left_radps, double right_radps, Duration d) {
    loop.run_for(d,
                 [&](Timestamp now) { master.set_wheel_velocities(left_radps, right_radps, now); });
  }

  // The wheel's true rotation (forward positive) from the plant, in rad.
  double true_left_rad() const { return Rad(left.plant().true_position_counts(), false); }
  double true_right_rad() const { return Rad(right.plant().true_position_counts(), true); }
  double Rad(double counts, bool inverted) const {
    const auto& g = master.options().geometry;
    return (inverted ? -1.0 : 1.0) * g.counts_to_rad(counts);
  }
  double true_left_radps() const {
    return master.options().geometry.counts_to_rad(left.plant().velocity());
  }
  double true_right_radps() const {
    return -master.options().geometry.counts_to_rad(right.plant().velocity());
  }

  SimClock clock;
  can::InProcessCanNetwork net;
  std::unique_ptr<can::CanBus> master_endpoint, left_bus, right_bus, head_bus;
  can::FaultyCanBus master_bus;
  sim::SimDrive left, right;
  std::unique_ptr<sim::SimDrive> head;  // when the options name a pan head
  DiffDriveMaster master;
  sim::CanLockstep loop;
  std::vector<can::CanFrameEvent> trace;
  bool master_alive = true;
};

}  // namespace omninav::motor::testing
