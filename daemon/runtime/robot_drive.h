// RobotDrive: the robot's drive train in robot mode — the CiA 402 master (drivers/motor) on its
// own CAN thread ("omni-can"), talking to the real wheel drives (and the stereo pan head) over a
// CanBus, normally SocketCAN on [can] interface.
//
// The CAN thread waits in epoll on the bus socket, a timerfd armed at the master's
// next_deadline() (absolute CLOCK_MONOTONIC: SYNC, heartbeat, timeouts) and a stop eventfd; each
// wake-up it takes the control thread's newest command, drains the bus into the master, steps
// it, and publishes the motor state and odometry. Control thread and CAN thread share nothing
// but Latest<T> mailboxes: no mutex, no allocation, no system call on the control cycle.
//
//   control --DriveCommand (wheel rad/s, stamp, pan, stamp)--> CAN     (Latest)
//   CAN     --motor::MotorState, motor::Odometry-->            anyone  (Latest)
//
// The command carries the control cycle's time: if the control thread stalls, the master's
// deadman (command_timeout) zeroes the wheels on its own; if this whole process dies, the drives'
// heartbeat consumers (drive_consumer_timeout_ms) stop them.
//
// Shutdown(): the CAN thread quick-stops and disables the drives (master.shutdown()), steps
// until the master reports shut down (or twice its shutdown_timeout), then ends; Shutdown()
// returns after joining it.
//
// Thread-safety: Command(), CommandPan(), odometry(), motor(), Shutdown() on the control thread
// (MotionBackend); motor_state() and odometry_state() from any thread.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <thread>

#include "daemon/config/config.h"
#include "daemon/runtime/motion.h"
#include "drivers/base/clock.h"
#include "drivers/base/latest.h"
#include "drivers/base/unique_fd.h"
#include "drivers/can/can_bus.h"
#include "drivers/motor/diff_drive_master.h"

namespace omninav {

struct RobotDriveOptions {
  bool realtime = false;  // SCHED_FIFO for the CAN thread
  int realtime_priority = 50;
  // Called once on the CAN thread when SCHED_FIFO was asked for: true if granted.
  std::function<void(bool granted)> on_realtime;
};

class RobotDrive final : public MotionBackend {
 public:
  // Opens the config's [can] interface (SocketCAN, filtered to the master's identifiers) and
  // starts the CAN thread on `clock` (CLOCK_MONOTONIC: the kernel's receive stamps are on it).
  static Result<std::unique_ptr<RobotDrive>> Open(const Config& config, const Clock& clock,
                                                  RobotDriveOptions options);
  // The same over any bus (tests: an in-process endpoint). `clock` must be the bus's time line.
  static Result<std::unique_ptr<RobotDrive>> Create(std::unique_ptr<can::CanBus> bus,
                                                    const motor::DiffDriveOptions& master_options,
                                                    const Clock& clock, RobotDriveOptions options);
  ~RobotDrive() override;
  RobotDrive(const RobotDrive&) = delete;
  RobotDrive& operator=(const RobotDrive&) = delete;

  // MotionBackend (control thread).
  void Advance(Timestamp) override {}  // the CAN thread runs on its own
  sm::OdometryInput odometry() const override;
  sm::MotorInput motor() const override;
  void Command(double v_mps, double w_radps, Timestamp now) override;
  void CommandPan(double pan_rad, Timestamp now) override;
  void Shutdown(Timestamp now) override;

  // Any thread. nullopt until the CAN thread's first step.
  std::optional<motor::MotorState> motor_state() const { return state_.read(); }
  std::optional<motor::Odometry> odometry_state() const { return odom_.read(); }
  // CAN thread loop iterations (wake-ups); for tests and the benchmark.
  uint64_t wakeups() const { return wakeups_.load(std::memory_order_relaxed); }
  bool running() const { return !finished_.load(std::memory_order_acquire); }

 private:
  struct DriveCommand {
    double left_radps, right_radps;
    Timestamp stamp;
    bool have_pan;
    double pan_rad;
    Timestamp pan_stamp;
  };

  RobotDrive(std::unique_ptr<can::CanBus> bus, const motor::DiffDriveOptions& options,
             const Clock& clock, RobotDriveOptions drive_options);
  Status Start();
  void Run();
  void Publish();

  std::unique_ptr<can::CanBus> bus_;
  motor::DiffDriveMaster master_;  // CAN thread only (after Start())
  const motor::WheelGeometry geometry_;
  const Clock& clock_;
  RobotDriveOptions options_;
  UniqueFd epoll_fd_, timer_fd_, stop_fd_;
  std::thread thread_;
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> finished_{false};
  std::atomic<uint64_t> wakeups_{0};

  Latest<DriveCommand> command_;
  Latest<motor::MotorState> state_;
  Latest<motor::Odometry> odom_;

  // Control-thread state: the command being assembled from Command() and CommandPan().
  DriveCommand pending_{};
};

}  // namespace omninav
