// RobotDrive (the robot-mode CAN thread) against two simulated CiA 402 drives on an in-process
// bus, on the real monotonic clock: bring-up to operation enabled, a forward command turns both
// wheels forward (the right drive is mounted mirrored), the deadman stops them when the control
// thread goes quiet, and Shutdown() disables the drives and ends the thread.
//
// Real time, so the waits are bounded polls of published state (never fixed sleeps), with limits
// far above what the steps need on a loaded machine.
#include <gtest/gtest.h>

#include <optional>

#include "daemon/runtime/realtime_sim_drives.h"
#include "daemon/runtime/robot_drive.h"
#include "drivers/base/clock.h"
#include "drivers/can/in_process_bus.h"

namespace omninav {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

motor::DiffDriveOptions Options() {
  motor::DiffDriveOptions o;
  o.geometry.wheel_radius_m = 0.08;
  o.geometry.track_m = 0.4;
  o.geometry.counts_per_rev = 4096;
  o.geometry.invert_right = true;
  // Generous link timeouts: a loaded CI machine must not read as a dead drive.
  o.drive_heartbeat_timeout = milliseconds(2000);
  o.drive_consumer_timeout_ms = 3000;  // the drives' view of a silent master
  o.odometry_timeout = milliseconds(500);
  o.sdo_timeout = milliseconds(500);
  o.boot_timeout = milliseconds(3000);
  o.command_timeout = milliseconds(300);
  return o;
}

// Polls `done` every control period (10 ms) for at most `limit`; `each` runs every period
// (the control thread's command).
template <typename Done, typename Each>
bool Poll(MonotonicClock& clock, Duration limit, Done done, Each each) {
  const Timestamp end = clock.now() + limit;
  Timestamp next = clock.now();
  while (clock.now() < end) {
    each(clock.now());
    if (done()) return true;
    next += milliseconds(10);
    clock.sleep_until(next);
  }
  return done();
}

TEST(RobotDrive, BringUpDriveDeadmanShutdown) {
  MonotonicClock clock;
  can::InProcessCanNetwork net(clock);
  const motor::DiffDriveOptions mo = Options();
  auto bus = net.connect("master", motor::DiffDriveMaster::Filters(mo));
  RealtimeSimDrives peers(net, clock);
  auto drive = RobotDrive::Create(std::move(bus), mo, clock, {});
  ASSERT_TRUE(drive.ok()) << drive.status().ToString();
  RobotDrive& d = **drive;

  // Bring-up: both drives enabled, the master's inputs fresh and operational.
  auto idle = [&](Timestamp now) { d.Command(0, 0, now); };
  ASSERT_TRUE(Poll(
      clock, seconds(10), [&] { return d.motor().operational; }, idle))
      << "drives never became operational";
  EXPECT_TRUE(d.motor().valid);
  EXPECT_FALSE(d.motor().fault);
  const auto t0 = peers.truth();
  ASSERT_TRUE(t0.has_value());
  EXPECT_EQ(t0->left_power, motor::PowerState::kOperationEnabled);
  EXPECT_EQ(t0->right_power, motor::PowerState::kOperationEnabled);

  // Forward at 0.2 m/s: the left counter counts up, the mirrored right one down (0.2 m/s on an
  // 8 cm wheel: 2.5 rad/s = 1630 counts/s), and the odometry (from the drives' TPDO2 positions)
  // moves forward.
  auto forward = [&](Timestamp now) { d.Command(0.2, 0, now); };
  std::optional<SimDriveTruth> moving;
  ASSERT_TRUE(Poll(
      clock, seconds(10),
      [&] {
        moving = peers.truth();
        return moving && moving->left_counts_per_s > 1000 && moving->right_counts_per_s < -1000;
      },
      forward))
      << "wheels not turning forward";
  ASSERT_TRUE(Poll(
      clock, seconds(10), [&] { return d.odometry().valid && d.odometry().pose.x_m > 0.05; },
      forward))
      << "odometry x " << d.odometry().pose.x_m;
  EXPECT_NEAR(d.odometry().pose.y_m, 0.0, 0.01);
  EXPECT_GT(d.odometry().v_mps, 0.1);
  EXPECT_FALSE(d.motor().fault);

  // The control thread goes quiet: the master's deadman zeroes the wheels on its own.
  auto quiet = [](Timestamp) {};
  ASSERT_TRUE(Poll(
      clock, seconds(5),
      [&] {
        auto t = peers.truth();
        return t && t->left_counts_per_s == 0 && t->right_counts_per_s == 0;
      },
      quiet))
      << "the wheels kept turning without commands";
  auto st = d.motor_state();
  ASSERT_TRUE(st.has_value());
  EXPECT_NE(st->stop_reasons & motor::stop::kDeadman, 0u);
  EXPECT_TRUE(d.running());

  // Shutdown: quick stop, disable; the thread ends.
  d.Shutdown(clock.now());
  EXPECT_FALSE(d.running());
  st = d.motor_state();
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(st->phase, motor::MasterPhase::kShutDown);
  ASSERT_TRUE(Poll(
      clock, seconds(2),
      [&] {
        auto t = peers.truth();
        return t && t->left_power != motor::PowerState::kOperationEnabled &&
               t->right_power != motor::PowerState::kOperationEnabled;
      },
      quiet));
}

TEST(RobotDrive, OpenFailsClearlyForAMissingInterface) {
  Config c;
  c.can.interface = "omninav-nope0";
  MonotonicClock clock;
  auto drive = RobotDrive::Open(c, clock, {});
  ASSERT_FALSE(drive.ok());
  EXPECT_NE(drive.status().message().find("omninav-nope0"), std::string::npos)
      << drive.status().message();
}

}  // namespace
}  // namespace omninav
