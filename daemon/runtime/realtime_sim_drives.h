// RealtimeSimDrives: simulated CiA 402 wheel drives (drivers/sim/drive) as live peers on a bus
// in real time, on a thread of their own — the way omninav-simdrive runs one on vcan0, for tests
// and benchmarks of the robot-mode CAN thread (RobotDrive) on a machine without CAN.
//
// The loop waits for a frame or the drives' next timer (at most 2 ms, for the ramps), handles the
// frames, then steps both drives. Their plant truth crosses to other threads through a Latest.
//
// Thread-safety: construct and destroy on one thread; truth() from any thread.
#pragma once

#include <atomic>
#include <memory>
#include <optional>
#include <thread>

#include "drivers/base/clock.h"
#include "drivers/base/latest.h"
#include "drivers/can/in_process_bus.h"
#include "drivers/motor/cia402.h"

namespace omninav {

struct SimDriveTruth {
  double left_counts_per_s, right_counts_per_s;  // the plants' true velocities
  motor::PowerState left_power, right_power;
};

class RealtimeSimDrives {
 public:
  // Nodes 1 (left) and 2 (right) on `net`; `clock` must be the network's clock.
  RealtimeSimDrives(can::InProcessCanNetwork& net, const Clock& clock);
  ~RealtimeSimDrives();
  RealtimeSimDrives(const RealtimeSimDrives&) = delete;
  RealtimeSimDrives& operator=(const RealtimeSimDrives&) = delete;

  std::optional<SimDriveTruth> truth() const { return truth_.read(); }

 private:
  void Run();
  const Clock& clock_;
  std::unique_ptr<can::CanBus> left_bus_, right_bus_;
  std::atomic<bool> stop_{false};
  Latest<SimDriveTruth> truth_;
  std::thread thread_;
};

}  // namespace omninav
