// The stereo pan head as the master's third CiA 402 node (profile position mode) against a
// simulated profile-position drive on the in-process bus: bring-up, the set-point handshake,
// reaching and following targets, limits, faults and recovery, and the fail-safe halts.
#include "drivers/motor/pan_head.h"

#include <gtest/gtest.h>

#include <cmath>

#include "drivers/motor/canopen_frames.h"
#include "tests/drivers/motor/bus_trace_check.h"
#include "tests/drivers/motor/motor_rig.h"

namespace omninav::motor::testing {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

struct HeadRig : MotorRig {
  HeadRig() : MotorRig(TestHeadOptions()) {}

  // Wheels at rest, the head commanded to `pan` every tick (the control thread's behaviour).
  void pan_for(double pan, Duration d) {
    loop.run_for(d, [&](Timestamp now) {
      master.set_wheel_velocities(0, 0, now);
      master.set_pan_target(pan, now);
    });
  }
  bool head_up(Duration limit = seconds(3)) {
    if (!bring_up()) return false;
    const Timestamp end = clock.now() + limit;
    while (clock.now() < end) {
      pan_for(0.0, milliseconds(1));
      if (master.head_state().motion_allowed && head->power() == PowerState::kOperationEnabled)
        return true;
    }
    return false;
  }
  // The head's true angle from its plant (the drive's counter), rad.
  double true_pan() const {
    return master.options().head.counts_to_rad(head->plant().counter_position());
  }
  double one_count() const { return master.options().head.counts_to_rad(1); }
};

TEST(PanHead, BringsUpTheHeadInProfilePositionMode) {
  HeadRig rig;
  ASSERT_TRUE(rig.head_up()) << "head " << ToString(rig.head->power()) << ", reasons 0x" << std::hex
                             << rig.master.head_state().stop_reasons;
  rig.pan_for(0.5, seconds(1));
  const MotorState s = rig.master.state();
  EXPECT_TRUE(s.head.present);
  EXPECT_EQ(s.head_drive.link, DriveLink::kOperational);
  EXPECT_EQ(s.head_drive.power, PowerState::kOperationEnabled);
  EXPECT_EQ(s.head_drive.mode_display, 1);
  EXPECT_EQ(s.head_drive.configurations, 1u);
  EXPECT_TRUE(s.motion_allowed) << "the wheels are unaffected by the head";
  // Configured as asked: mode 1, profile, limits, window, asynchronous RPDO1.
  const PanHeadOptions& h = rig.master.options().head;
  const auto& od = rig.head->od();
  EXPECT_EQ(rig.head->mode(), 1);
  EXPECT_EQ(od.get(od::kProfileVelocity, 0), h.rate_to_counts(h.max_speed_radps));
  EXPECT_EQ(od.get(od::kProfileAcceleration, 0), h.rate_to_counts(h.accel_radps2));
  EXPECT_EQ(od.get_i32(od::kSoftwarePositionLimit, 1), h.rad_to_counts(h.min_pan_rad));
  EXPECT_EQ(od.get_i32(od::kSoftwarePositionLimit, 2), h.rad_to_counts(h.max_pan_rad));
  EXPECT_EQ(od.get(od::kRpdo1Comm, 2), 255u);
  EXPECT_EQ(od.get(od::kTpdo2Comm, 2), 1u);
  EXPECT_EQ(od.get(od::kConsumerHeartbeat, 1), (0x7Fu << 16) | 300u);
  EXPECT_EQ(s.counters.bad_unknown_id, 0u);
  EXPECT_EQ(s.counters.bad_dlc, 0u);
  EXPECT_EQ(rig.head->stats().sdo_aborts_sent, 0u);
  EXPECT_EQ(rig.head->stats().rpdo_bad_length, 0u);

  TraceExpectations want;
  want.position_nodes = {3};
  want.expect_motion = false;  // the wheels stood still
  const TraceReport report = CheckCia402Trace(rig.trace, want);
  EXPECT_TRUE(report.ok()) << report.summary();
  want.drive_nodes = {};
  want.expect_motion = true;  // the head's set-point handshake is on the bus
  const TraceReport head_report = CheckCia402Trace(rig.trace, want);
  EXPECT_TRUE(head_report.ok()) << head_report.summary();
}

TEST(PanHead, SetpointHandshakeTakesOneCycle) {
  HeadRig rig;
  ASSERT_TRUE(rig.head_up());
  rig.pan_for(0.0, milliseconds(200));
  const PanHeadState before = rig.master.head_state();
  rig.trace.clear();
  const Timestamp t0 = rig.clock.now();
  rig.pan_for(0.3, milliseconds(40));
  const PanHeadState after = rig.master.head_state();
  EXPECT_EQ(after.setpoints_acknowledged, before.setpoints_acknowledged + 1);
  EXPECT_NEAR(after.setpoint_rad, 0.3, rig.one_count());
  EXPECT_EQ(after.setpoint_timeouts, 0u);
  // On the bus: bit 4 up with the target -> statusword bit 12 -> bit 4 down -> bit 12 down.
  Timestamp rise{0}, ack{0}, fall{0}, ack_clear{0};
  for (const auto& e : rig.trace) {
    const uint16_t w = e.frame.len >= 2 ? GetU16(e.frame.data) : 0;
    if (e.id() == cob::kRpdo1 + 3 && rise.count() == 0 && (w & cw::kNewSetpoint)) {
      rise = e.timestamp;
      EXPECT_EQ(GetI32(e.frame.data + 2), rig.master.options().head.rad_to_counts(0.3));
      EXPECT_NE(w & cw::kChangeSetImmediately, 0);
      EXPECT_EQ(w & cw::kHalt, 0);
    } else if (e.id() == cob::kTpdo1 + 3 && rise.count() && ack.count() == 0 &&
               (w & sw::kSetpointAcknowledge)) {
      ack = e.timestamp;
    } else if (e.id() == cob::kRpdo1 + 3 && ack.count() && fall.count() == 0 &&
               !(w & cw::kNewSetpoint)) {
      fall = e.timestamp;
    } else if (e.id() == cob::kTpdo1 + 3 && fall.count() && ack_clear.count() == 0 &&
               !(w & sw::kSetpointAcknowledge)) {
      ack_clear = e.timestamp;
    }
  }
  ASSERT_GT(rise.count(), 0);
  ASSERT_GT(ack.count(), 0);
  ASSERT_GT(fall.count(), 0);
  ASSERT_GT(ack_clear.count(), 0);
  // The command goes out at the next SYNC (<= 10 ms), is seen acknowledged at the SYNC after,
  // and bit 4 drops in the same tick as that TPDO arrives.
  EXPECT_LE(rise - t0, milliseconds(10));
  EXPECT_LE(ack - rise, milliseconds(10));
  EXPECT_EQ(fall, ack);
}

TEST(PanHead, ReachesTheTargetOnATrapezoidAndReportsTheMeasuredAngle) {
  HeadRig rig;
  ASSERT_TRUE(rig.head_up());
  rig.pan_for(0.0, milliseconds(100));
  // 0.8 rad at 3 rad/s, 12 rad/s^2: 0.25 s up (0.375 rad), 0.25 s down (0.375 rad), and
  // 0.05 rad at full speed: about 0.52 s of motion.
  const Timestamp t0 = rig.clock.now();
  double peak = 0;
  while (rig.clock.now() - t0 < milliseconds(400)) {
    rig.pan_for(0.8, milliseconds(1));
    peak = std::max(
        peak, std::abs(rig.master.options().head.counts_to_rad(rig.head->plant().velocity())));
  }
  PanHeadState s = rig.master.head_state();
  EXPECT_FALSE(s.target_reached);
  EXPECT_GT(s.position_rad, 0.2);
  EXPECT_LT(s.position_rad, 0.8);
  EXPECT_LE(peak, 3.0 + 1e-3);
  EXPECT_GT(peak, 2.9);
  // The measured angle is the drive's 0x6064 latched at the last SYNC: it trails the true angle
  // by at most one 10 ms cycle at 3 rad/s.
  EXPECT_NEAR(s.position_rad, rig.true_pan(), 3.0 * 0.010 + rig.one_count());
  EXPECT_TRUE(s.position_valid);
  rig.pan_for(0.8, milliseconds(300));
  s = rig.master.head_state();
  EXPECT_TRUE(s.target_reached);
  EXPECT_NEAR(s.position_rad, 0.8, rig.one_count());
  EXPECT_NEAR(rig.true_pan(), 0.8, rig.one_count());
  EXPECT_EQ(s.velocity_radps, 0.0);
  EXPECT_FALSE(s.halted);
  EXPECT_EQ(s.stop_reasons, 0u);
}

TEST(PanHead, FollowsAMovingTarget) {
  HeadRig rig;
  ASSERT_TRUE(rig.head_up());
  const Timestamp t0 = rig.clock.now();
  double worst = 0;
  rig.loop.run_for(seconds(6), [&](Timestamp now) {
    const double t = ToSeconds(now - t0);
    rig.master.set_wheel_velocities(0, 0, now);
    rig.master.set_pan_target(0.6 * std::sin(1.5 * t), now);
    if (t > 1.0) worst = std::max(worst, std::abs(rig.true_pan() - 0.6 * std::sin(1.5 * t)));
  });
  // 0.9 rad/s peak: well inside the profile; the lag is a set-point or two (10-20 ms) plus the
  // re-target threshold.
  EXPECT_LT(worst, 0.05);
  const PanHeadState s = rig.master.head_state();
  EXPECT_GT(s.setpoints_acknowledged, 200u);
  EXPECT_EQ(s.setpoint_timeouts, 0u);
}

TEST(PanHead, CommandsAreClampedToTheLimitsAndNonFiniteOnesIgnored) {
  HeadRig rig;
  ASSERT_TRUE(rig.head_up());
  rig.pan_for(2.5, seconds(2));
  PanHeadState s = rig.master.head_state();
  EXPECT_NEAR(s.position_rad, 1.4, rig.one_count());
  EXPECT_NEAR(s.commanded_rad, 1.4, 1e-12);
  EXPECT_GT(s.commands_clamped, 0u);
  rig.pan_for(-3.0, seconds(2));
  EXPECT_NEAR(rig.master.head_state().position_rad, -1.4, rig.one_count());
  rig.pan_for(NAN, milliseconds(50));
  s = rig.master.head_state();
  EXPECT_GT(s.bad_commands, 0u);
  EXPECT_NEAR(s.commanded_rad, -1.4, 1e-12) << "the last good command stays";
}

TEST(PanHead, StaleCommandHaltsTheHeadAndAFreshOneResumes) {
  HeadRig rig;
  ASSERT_TRUE(rig.head_up());
  rig.pan_for(-1.4, seconds(2));
  rig.pan_for(1.4, milliseconds(100));  // a 2.8 rad move (1.2 s) is under way...
  // ... and the commands stop (the control thread hung). Only the wheels keep being commanded.
  auto wheels_only = [&](Duration d) {
    rig.loop.run_for(d, [&](Timestamp now) { rig.master.set_wheel_velocities(0, 0, now); });
  };
  wheels_only(milliseconds(290));
  EXPECT_EQ(rig.master.head_state().stop_reasons & stop::kDeadman, 0u);
  const double at_timeout = rig.true_pan();
  wheels_only(milliseconds(20));
  PanHeadState s = rig.master.head_state();
  EXPECT_NE(s.stop_reasons & stop::kDeadman, 0u);
  EXPECT_TRUE(s.halted);
  EXPECT_NE(rig.master.state().head_drive.controlword & cw::kHalt, 0);
  wheels_only(milliseconds(400));
  // It stopped short of the target (halt ramps with 0x6084 and holds) and stays enabled.
  EXPECT_EQ(rig.head->plant().velocity(), 0.0);
  EXPECT_LT(rig.true_pan(), 0.5);
  EXPECT_GT(rig.true_pan(), at_timeout);
  EXPECT_EQ(rig.head->power(), PowerState::kOperationEnabled);
  EXPECT_TRUE(rig.master.state().motion_allowed) << "the wheels do not depend on the head";
  rig.pan_for(1.4, seconds(1));
  EXPECT_NEAR(rig.true_pan(), 1.4, rig.one_count());
  EXPECT_EQ(rig.master.head_state().stop_reasons, 0u);
}

TEST(PanHead, DriveFaultStopsTheHeadThenRecovers) {
  HeadRig rig;
  ASSERT_TRUE(rig.head_up());
  rig.pan_for(1.0, milliseconds(200));
  rig.head->inject_fault(emcy::kOverCurrent, rig.clock.now());
  rig.pan_for(1.0, milliseconds(50));
  PanHeadState s = rig.master.head_state();
  EXPECT_NE(s.stop_reasons & stop::kDriveFault, 0u);
  EXPECT_EQ(rig.master.state().head_drive.last_emcy_code, emcy::kOverCurrent);
  EXPECT_EQ(rig.master.state().stop_reasons, 0u) << "wheels unaffected";
  rig.pan_for(1.0, milliseconds(100));
  EXPECT_EQ(rig.head->power(), PowerState::kFault);
  EXPECT_EQ(rig.head->plant().velocity(), 0.0);
  EXPECT_LT(rig.true_pan(), 0.9);
  // The ladder resets the fault after the hold-off; a new set-point finishes the move.
  rig.pan_for(1.0, seconds(2));
  s = rig.master.head_state();
  EXPECT_EQ(rig.head->power(), PowerState::kOperationEnabled);
  EXPECT_EQ(s.stop_reasons, 0u);
  EXPECT_GE(rig.master.state().head_drive.fault_resets, 1u);
  EXPECT_NEAR(rig.true_pan(), 1.0, rig.one_count());
  EXPECT_TRUE(s.target_reached);
}

TEST(PanHead, RebootedHeadIsReconfiguredAndMovesAgain) {
  HeadRig rig;
  ASSERT_TRUE(rig.head_up());
  rig.pan_for(0.5, seconds(1));
  rig.head->reboot(rig.clock.now());
  rig.pan_for(0.5, milliseconds(30));
  EXPECT_NE(rig.master.head_state().stop_reasons, 0u);
  rig.pan_for(-0.5, seconds(2));
  const MotorState s = rig.master.state();
  EXPECT_EQ(s.head_drive.configurations, 2u);
  EXPECT_EQ(rig.head->mode(), 1);
  EXPECT_EQ(s.head.stop_reasons, 0u);
  // The counter restarted at zero where the head stood (0.5 rad): -0.5 is 1 rad away from there.
  EXPECT_NEAR(s.head.position_rad, -0.5, rig.one_count());
  EXPECT_EQ(s.stop_reasons, 0u);
}

TEST(PanHead, BusOffAndLostFeedbackHaltTheHead) {
  HeadRig rig;
  ASSERT_TRUE(rig.head_up());
  rig.pan_for(-1.0, milliseconds(100));
  rig.master_bus.inject_error(can::MakeErrorFrame(CAN_ERR_BUSOFF));
  rig.pan_for(-1.0, milliseconds(20));
  EXPECT_NE(rig.master.head_state().stop_reasons & stop::kBusOff, 0u);
  EXPECT_TRUE(rig.master.head_state().halted);
  rig.pan_for(-1.0, seconds(1));
  EXPECT_EQ(rig.master.head_state().stop_reasons, 0u);
  EXPECT_NEAR(rig.true_pan(), -1.0, rig.one_count());
  // The head's TPDO2 stops reaching the master: no measured angle, so no motion.
  can::CanFaultOptions drop;
  drop.rx_drop_probability = 1.0;
  drop.match_id = cob::kTpdo2 + 3;
  drop.match_mask = CAN_SFF_MASK;
  rig.master_bus.set_options(drop);
  rig.pan_for(0.5, milliseconds(80));
  PanHeadState s = rig.master.head_state();
  EXPECT_NE(s.stop_reasons & stop::kOdometryLoss, 0u);
  EXPECT_FALSE(s.position_valid);
  EXPECT_TRUE(s.halted);
  EXPECT_EQ(rig.master.state().stop_reasons, 0u) << "the wheels' odometry is fine";
  rig.master_bus.set_options({});
  rig.pan_for(0.5, seconds(1));
  EXPECT_NEAR(rig.true_pan(), 0.5, rig.one_count());
}

TEST(PanHead, SilentMasterMakesTheHeadStopItself) {
  HeadRig rig;
  ASSERT_TRUE(rig.head_up());
  rig.pan_for(1.3, milliseconds(50));
  rig.master_alive = false;
  rig.loop.run_for(milliseconds(400));
  EXPECT_EQ(rig.head->power(), PowerState::kFault);
  EXPECT_EQ(rig.head->stats().consumer_timeouts, 1u);
  EXPECT_EQ(rig.head->plant().velocity(), 0.0);
}

TEST(PanHead, ShutdownDisablesTheHeadToo) {
  HeadRig rig;
  ASSERT_TRUE(rig.head_up());
  rig.pan_for(0.4, seconds(1));
  rig.master.shutdown(rig.clock.now());
  while (!rig.master.shut_down() && rig.clock.now() < Timestamp{seconds(200)}) rig.loop.tick();
  ASSERT_TRUE(rig.master.shut_down());
  rig.loop.run_for(milliseconds(50));
  EXPECT_EQ(rig.head->nmt(), NmtState::kPreOperational);
  EXPECT_EQ(rig.head->power(), PowerState::kSwitchOnDisabled);
}

TEST(PanHead, OptionsAreValidated) {
  DiffDriveOptions o = TestHeadOptions();
  EXPECT_TRUE(o.Validate().ok());
  o.head.node_id = o.left_node_id;
  EXPECT_FALSE(o.Validate().ok());
  o = TestHeadOptions();
  o.head.min_pan_rad = 1.0;
  o.head.max_pan_rad = 0.5;
  EXPECT_FALSE(o.Validate().ok());
  o = TestHeadOptions();
  o.head.max_speed_radps = 0;
  EXPECT_FALSE(o.Validate().ok());
  o = TestHeadOptions();
  o.head.node_id = 0;  // no head
  EXPECT_TRUE(o.Validate().ok());
  MotorRig rig(o);
  ASSERT_TRUE(rig.bring_up());
  EXPECT_FALSE(rig.master.head_state().present);
  for (const auto& e : rig.trace) EXPECT_NE(e.id() & cob::kNodeMask, 3u);
}

}  // namespace
}  // namespace omninav::motor::testing
