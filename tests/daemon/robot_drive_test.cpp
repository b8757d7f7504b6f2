// RobotDrive (the robot-mode CAN thread) against two simulated CiA 402 drives on an in-process
// bus, on the real monotonic clock: bring-up to operation enabled, a forward command turns both
// wheels forward (the right drive is mounted mirrored), the deadman stops them when the control
// thread goes quiet, and Shutdown() disables the drives and ends the thread.
//
// Real time, so the waits are bounded polls of published state (never fixed sleeps), with limits
// far above what the steps need on a loaded machine.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "daemon/runtime/robot_drive.h"
#include "drivers/base/clock.h"
#include "drivers/base/latest.h"
#include "drivers/can/in_process_bus.h"
#include "drivers/sim/drive/sim_drive.h"

namespace omninav {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

struct PeerTruth {
  double left_counts_per_s, right_counts_per_s;  // the plants' true velocities
  motor::PowerState left_power, right_power;
};

// The two drives on their own thread, as omninav-simdrive runs them: wait for a frame or a
// timer, frames first, then step. The truth crosses to the test through a Latest.
class Peers {
 public:
  Peers(can::InProcessCanNetwork& net, const Clock& clock)
      : clock_(clock), left_bus_(net.connect("left")), right_bus_(net.connect("right")) {
    thread_ = std::thread([this] { Run(); });
  }
  ~Peers() {
    stop_.store(true);
    thread_.join();
  }
  std::optional<PeerTruth> truth() const { return truth_.read(); }

 private:
  void Run() {
    sim::SimDriveOptions lo, ro;
    lo.node_id = 1;
    ro.node_id = 2;
    sim::SimDrive left(*left_bus_, lo, clock_.now()), right(*right_bus_, ro, clock_.now());
    while (!stop_.load()) {
      const Timestamp now = clock_.now();
      const Timestamp due =
          std::min(left.next_deadline(milliseconds(2)), right.next_deadline(milliseconds(2)));
      if (due > now) left_bus_->wait(due - now);
      left.process_bus();
      right.process_bus();
      left.step(clock_.now());
      right.step(clock_.now());
      PeerTruth t{};
      t.left_counts_per_s = left.plant().velocity();
      t.right_counts_per_s = right.plant().velocity();
      t.left_power = left.power();
      t.right_power = right.power();
      truth_.write(t);
    }
  }
  const Clock& clock_;
  std::unique_ptr<can::CanBus> left_bus_, right_bus_;
  std::atomic<bool> stop_{false};
  Latest<PeerTruth> truth_;
  std::thread thread_;
};

motor::DiffDriveOptions Options() {
  motor::DiffDriveOptions o;
  o.geometry.wheel_radius_m = 0.08;
  o.geometry.track_m = 0.4;
  o.geometry.counts_per_rev = 4096;
  o.geometry.invert_right = true;
  // Generous link timeouts: a loaded CI machine must not read as a dead drive.
  o.drive_heartbeat_timeout = milliseconds(2000);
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
  Peers peers(net, clock);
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

  // Forward at 0.2 m/s: the left counter counts up, the mirrored right one down, and the
  // odometry (from the drives' TPDO2 positions) moves forward.
  auto forward = [&](Timestamp now) { d.Command(0.2, 0, now); };
  ASSERT_TRUE(Poll(
      clock, seconds(10), [&] { return d.odometry().valid && d.odometry().pose.x_m > 0.05; },
      forward))
      << "odometry x " << d.odometry().pose.x_m;
  const auto moving = peers.truth();
  ASSERT_TRUE(moving.has_value());
  // 0.2 m/s on an 8 cm wheel: 2.5 rad/s = 1630 counts/s.
  EXPECT_GT(moving->left_counts_per_s, 1000);
  EXPECT_LT(moving->right_counts_per_s, -1000);
  EXPECT_NEAR(d.odometry().pose.y_m, 0.0, 0.01);
  EXPECT_GT(d.odometry().v_mps, 0.1);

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
