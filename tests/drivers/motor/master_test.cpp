#include "drivers/motor/diff_drive_master.h"

#include <gtest/gtest.h>

#include <cmath>

#include "drivers/motor/canopen_frames.h"
#include "tests/drivers/motor/bus_trace_check.h"
#include "tests/drivers/motor/motor_rig.h"

namespace omninav::motor::testing {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

TEST(DiffDriveMaster, BringsUpBothDrivesWithTheFullSequence) {
  MotorRig rig;
  ASSERT_TRUE(rig.bring_up()) << "left " << ToString(rig.left.power()) << ", right "
                              << ToString(rig.right.power());
  rig.drive(2.0, 2.0, milliseconds(500));
  const MotorState s = rig.master.state();
  EXPECT_EQ(s.phase, MasterPhase::kRunning);
  EXPECT_TRUE(s.motion_allowed);
  for (const DriveStatus& d : s.drives) {
    EXPECT_EQ(d.link, DriveLink::kOperational);
    EXPECT_EQ(d.power, PowerState::kOperationEnabled);
    EXPECT_EQ(d.configurations, 1u);
    EXPECT_EQ(d.mode_display, 3);
  }
  // The drives were configured as asked, not left on their vendor defaults.
  EXPECT_EQ(rig.left.mode(), 3);
  EXPECT_EQ(rig.left.od().get(od::kProducerHeartbeat, 0), 100u);
  EXPECT_EQ(rig.left.od().get(od::kConsumerHeartbeat, 1), (0x7Fu << 16) | 300u);
  EXPECT_EQ(rig.left.od().get(od::kTpdo1Comm + 2, 1) & kPdoCobIdInvalid, kPdoCobIdInvalid);
  // Nothing unexpected on the bus (vendor-default TPDO3 would show up as unknown ids).
  EXPECT_EQ(s.counters.bad_unknown_id, 0u);
  EXPECT_EQ(s.counters.bad_dlc, 0u);
  EXPECT_EQ(s.counters.bad_sdo, 0u);
  EXPECT_EQ(s.counters.tx_errors, 0u);
  EXPECT_EQ(rig.left.stats().sdo_aborts_sent, 0u);

  TraceReport report = CheckCia402Trace(rig.trace, TraceExpectations{});
  EXPECT_TRUE(report.ok()) << report.summary();
  EXPECT_NEAR(report.sync_median_ms, 10.0, 0.01);
}

TEST(DiffDriveMaster, TraceCheckerCatchesAMissingLadderHop) {
  MotorRig rig;
  ASSERT_TRUE(rig.bring_up());
  rig.drive(1.0, 1.0, milliseconds(200));
  std::vector<can::CanFrameEvent> broken;
  for (const auto& e : rig.trace)
    if (!(e.id() == cob::kRpdo1 + 1 && e.frame.len == 6 && GetU16(e.frame.data) == 0x0007))
      broken.push_back(e);
  EXPECT_FALSE(CheckCia402Trace(broken, TraceExpectations{}).ok());
}

TEST(DiffDriveMaster, TracksAVelocityProfile) {
  MotorRig rig;
  ASSERT_TRUE(rig.bring_up());
  // Forward, turn, reverse: each held long enough for the 20 rad/s^2 ramp to settle.
  const struct { double l, r; } profile[] = {{5.0, 5.0}, {2.0, 6.0}, {-3.0, -3.0}, {0.0, 0.0}};
  for (const auto& p : profile) {
    rig.drive(p.l, p.r, seconds(1));
    EXPECT_NEAR(rig.true_left_radps(), p.l, 0.01);
    EXPECT_NEAR(rig.true_right_radps(), p.r, 0.01);
    // The odometry's wheel rates come from one cycle's position delta: one encoder count per
    // 10 ms cycle is 0.153 rad/s of quantisation.
    const double one_count_per_cycle = 2 * M_PI / 4096 / 0.01;
    const Odometry o = rig.master.odometry();
    EXPECT_NEAR(o.left_wheel_radps, p.l, one_count_per_cycle * 1.01);
    EXPECT_NEAR(o.right_wheel_radps, p.r, one_count_per_cycle * 1.01);
  }
}

TEST(DiffDriveMaster, RampsAtTheConfiguredAcceleration) {
  MotorRig rig;
  ASSERT_TRUE(rig.bring_up());
  // 20 rad/s^2: after 100 ms of a 10 rad/s command the wheel turns at about 2 rad/s (plus the
  // one-cycle latency of synchronous RPDOs).
  rig.drive(10.0, 10.0, milliseconds(100));
  EXPECT_GT(rig.true_left_radps(), 1.4);
  EXPECT_LT(rig.true_left_radps(), 2.1);
}

TEST(DiffDriveMaster, OdometryFollowsThePlant) {
  MotorRig rig;
  ASSERT_TRUE(rig.bring_up());
  const double l0 = rig.true_left_rad(), r0 = rig.true_right_rad();
  const Odometry start = rig.master.odometry();
  rig.drive(6.0, 6.0, seconds(2));
  rig.drive(2.0, 5.0, seconds(3));
  rig.drive(0.0, 0.0, seconds(1));
  const Odometry o = rig.master.odometry();
  // Wheel angles agree with the plant to within the quantisation of one count.
  const double count_rad = 2 * M_PI / 4096;
  EXPECT_NEAR(o.left_wheel_rad - start.left_wheel_rad, rig.true_left_rad() - l0, 2 * count_rad);
  EXPECT_NEAR(o.right_wheel_rad - start.right_wheel_rad, rig.true_right_rad() - r0, 2 * count_rad);
  // Pose: integrate the plant's own wheel travel the same way, at 1 kHz, for the reference.
  EXPECT_GT(o.x_m, 1.0);
  EXPECT_GT(o.theta_rad, 0.5);
  EXPECT_NEAR(o.theta_rad, ((rig.true_right_rad() - r0) - (rig.true_left_rad() - l0)) * 0.1 / 0.5,
              0.01);
  EXPECT_GT(o.covariance[0] + o.covariance[4], 0.0);
  EXPECT_EQ(rig.master.state().counters.odometry_frames_lost, 0u);
  EXPECT_GT(o.stamp.count(), 0);
}

TEST(DiffDriveMaster, DeadmanStopsTheWheelsWhenCommandsGoStale) {
  MotorRig rig;
  ASSERT_TRUE(rig.bring_up());
  rig.drive(5.0, 5.0, seconds(1));
  ASSERT_NEAR(rig.true_left_radps(), 5.0, 0.01);
  // No more commands: after command_timeout (200 ms) the targets are zero.
  rig.loop.run_for(milliseconds(190));
  EXPECT_EQ(rig.master.state().stop_reasons & stop::kDeadman, 0u);
  rig.loop.run_for(milliseconds(30));
  EXPECT_NE(rig.master.state().stop_reasons & stop::kDeadman, 0u);
  EXPECT_EQ(rig.left.target_velocity(), 0);
  EXPECT_EQ(rig.right.target_velocity(), 0);
  rig.loop.run_for(milliseconds(400));
  EXPECT_NEAR(rig.true_left_radps(), 0.0, 1e-6);
  EXPECT_NEAR(rig.true_right_radps(), 0.0, 1e-6);
  // The drives stay enabled: a fresh command moves them again.
  rig.drive(1.0, 1.0, seconds(1));
  EXPECT_NEAR(rig.true_left_radps(), 1.0, 0.01);
}

TEST(DiffDriveMaster, DriveFaultStopsBothWheelsThenRecovers) {
  MotorRig rig;
  ASSERT_TRUE(rig.bring_up());
  rig.drive(4.0, 4.0, seconds(1));
  rig.left.inject_fault(emcy::kOverCurrent, rig.clock.now());
  rig.drive(4.0, 4.0, milliseconds(50));
  MotorState s = rig.master.state();
  EXPECT_NE(s.stop_reasons & stop::kDriveFault, 0u);
  EXPECT_EQ(s.drives[0].last_emcy_code, emcy::kOverCurrent);
  // The healthy wheel is stopped too: a differential drive must not turn on one wheel.
  EXPECT_EQ(rig.right.target_velocity(), 0);
  rig.drive(4.0, 4.0, milliseconds(200));
  EXPECT_EQ(rig.left.power(), PowerState::kFault);
  EXPECT_NEAR(rig.true_right_radps(), 0.0, 0.5);
  // After the hold-off the master resets the fault, climbs the ladder and goes on.
  rig.drive(4.0, 4.0, seconds(2));
  s = rig.master.state();
  EXPECT_EQ(rig.left.power(), PowerState::kOperationEnabled);
  EXPECT_EQ(s.stop_reasons, 0u);
  EXPECT_EQ(s.drives[0].faults, 1u);
  EXPECT_GE(s.drives[0].fault_resets, 1u);
  EXPECT_EQ(s.drives[0].last_emcy_code, emcy::kNoError);
  EXPECT_NEAR(rig.true_left_radps(), 4.0, 0.01);
  EXPECT_NEAR(rig.true_right_radps(), 4.0, 0.01);
}

TEST(DiffDriveMaster, RebootedDriveIsReconfiguredAndOdometryDoesNotJump) {
  MotorRig rig;
  ASSERT_TRUE(rig.bring_up());
  rig.drive(3.0, 3.0, seconds(1));
  const Odometry before = rig.master.odometry();
  rig.right.reboot(rig.clock.now());
  rig.drive(3.0, 3.0, milliseconds(30));
  EXPECT_EQ(rig.right.target_velocity(), 0);
  rig.drive(3.0, 3.0, seconds(2));
  const MotorState s = rig.master.state();
  EXPECT_EQ(s.drives[1].configurations, 2u);
  EXPECT_GE(s.drives[1].boot_ups, 2u);
  EXPECT_EQ(rig.right.mode(), 3);
  EXPECT_EQ(rig.right.power(), PowerState::kOperationEnabled);
  EXPECT_EQ(s.stop_reasons, 0u);
  EXPECT_NEAR(rig.true_right_radps(), 3.0, 0.01);
  // The drive's counter restarted at zero; the pose kept going forward without a jump.
  const Odometry after = rig.master.odometry();
  EXPECT_GT(after.x_m, before.x_m);
  EXPECT_LT(after.x_m - before.x_m, 2.0 * 3.0 * 0.1 + 0.05);
  EXPECT_LT(std::abs(after.theta_rad - before.theta_rad), 0.5);
}

TEST(DiffDriveMaster, SilentMasterMakesTheDrivesStopThemselves) {
  MotorRig rig;
  ASSERT_TRUE(rig.bring_up());
  rig.drive(5.0, 5.0, seconds(1));
  // The master process dies: no SYNC, no RPDO, no heartbeat. The drives hold their last target
  // until their heartbeat consumer (300 ms) fires, then fault and ramp down with 0x6085.
  rig.master_alive = false;
  const Timestamp died = rig.clock.now();
  while (rig.left.power() == PowerState::kOperationEnabled && rig.clock.now() - died < seconds(1))
    rig.loop.tick();
  Timestamp last_heartbeat{0};
  for (const auto& e : rig.trace)
    if (e.id() == cob::kHeartbeat + 0x7F) last_heartbeat = e.timestamp;
  ASSERT_LE(last_heartbeat, died);
  // The consumer measures from the last heartbeat it heard: 300 ms, to within a 1 ms tick.
  const Duration reaction = rig.clock.now() - last_heartbeat;
  EXPECT_GT(reaction, milliseconds(300));
  EXPECT_LE(reaction, milliseconds(302));
  EXPECT_EQ(rig.left.stats().consumer_timeouts, 1u);
  EXPECT_EQ(rig.right.stats().consumer_timeouts, 1u);
  // 5 rad/s at 60 rad/s^2: stopped within ~85 ms more.
  rig.loop.run_for(milliseconds(100));
  EXPECT_EQ(rig.left.power(), PowerState::kFault);
  EXPECT_NEAR(rig.true_left_radps(), 0.0, 1e-6);
  EXPECT_NEAR(rig.true_right_radps(), 0.0, 1e-6);
}

TEST(DiffDriveMaster, BusOffHoldsTheWheelsUntilTheBusRecovers) {
  MotorRig rig;
  ASSERT_TRUE(rig.bring_up());
  rig.drive(4.0, 4.0, seconds(1));
  rig.master_bus.inject_error(can::MakeErrorFrame(CAN_ERR_BUSOFF));
  rig.drive(4.0, 4.0, milliseconds(20));
  EXPECT_TRUE(rig.master.state().bus_off);
  EXPECT_EQ(rig.left.target_velocity(), 0);
  rig.drive(4.0, 4.0, milliseconds(400));
  EXPECT_FALSE(rig.master.state().bus_off);
  rig.drive(4.0, 4.0, seconds(1));
  EXPECT_NEAR(rig.true_left_radps(), 4.0, 0.01);
  EXPECT_EQ(rig.master.state().counters.bus_off_events, 1u);
  // Error passive is worth a warning, not a stop.
  rig.master_bus.inject_error(can::MakeErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE));
  rig.drive(4.0, 4.0, milliseconds(50));
  EXPECT_EQ(rig.master.state().stop_reasons, 0u);
  EXPECT_EQ(rig.master.state().counters.error_passive_events, 1u);
}

TEST(DiffDriveMaster, LostOdometryFramesStopTheWheels) {
  MotorRig rig;
  ASSERT_TRUE(rig.bring_up());
  rig.drive(4.0, 4.0, seconds(1));
  can::CanFaultOptions drop;
  drop.rx_drop_probability = 1.0;
  drop.match_id = cob::kTpdo2 + 1;
  drop.match_mask = CAN_SFF_MASK;
  rig.master_bus.set_options(drop);
  rig.drive(4.0, 4.0, milliseconds(70));
  EXPECT_NE(rig.master.state().stop_reasons & stop::kOdometryLoss, 0u);
  EXPECT_EQ(rig.left.target_velocity(), 0);
  rig.master_bus.set_options({});
  rig.drive(4.0, 4.0, seconds(1));
  EXPECT_EQ(rig.master.state().stop_reasons, 0u);
  EXPECT_GE(rig.master.state().counters.odometry_frames_lost, 5u);
}

TEST(DiffDriveMaster, SurvivesLossyDelayedDuplicatedTrafficAndEnobufs) {
  MotorRig rig;
  ASSERT_TRUE(rig.bring_up());
  can::CanFaultOptions f;
  f.rx_drop_probability = 0.02;
  f.rx_duplicate_probability = 0.02;
  f.rx_delay_probability = 0.02;
  f.delay = milliseconds(4);
  f.tx_drop_probability = 0.01;
  f.seed = 42;
  rig.master_bus.set_options(f);
  for (int i = 0; i < 20; ++i) {
    rig.master_bus.inject_enobufs(3);  // more than tx_retries: one frame lost each time
    rig.drive(3.0, 3.0, milliseconds(100));
  }
  const MotorState s = rig.master.state();
  EXPECT_GT(s.counters.tx_errors, 0u);
  EXPECT_NEAR(rig.true_left_radps(), 3.0, 0.05);
  EXPECT_NEAR(rig.true_right_radps(), 3.0, 0.05);
  EXPECT_EQ(s.drives[0].link, DriveLink::kOperational);
  EXPECT_EQ(s.drives[1].link, DriveLink::kOperational);
  // Wheel angles never drift: positions are absolute.
  rig.master_bus.set_options({});
  rig.drive(0.0, 0.0, seconds(1));
  const double count_rad = 2 * M_PI / 4096;
  EXPECT_NEAR(rig.master.odometry().left_wheel_rad, rig.true_left_rad() - rig.Rad(0, false),
              1e3 * count_rad);
}

TEST(DiffDriveMaster, ShutdownQuickStopsDisablesAndLeavesOperational) {
  MotorRig rig;
  ASSERT_TRUE(rig.bring_up());
  rig.drive(5.0, 5.0, seconds(1));
  rig.master.shutdown(rig.clock.now());
  while (!rig.master.shut_down() && rig.clock.now() < Timestamp{seconds(200)}) rig.loop.tick();
  ASSERT_TRUE(rig.master.shut_down());
  EXPECT_NEAR(rig.true_left_radps(), 0.0, 1e-6);
  rig.loop.run_for(milliseconds(50));
  EXPECT_EQ(rig.left.nmt(), NmtState::kPreOperational);
  EXPECT_EQ(rig.left.power(), PowerState::kSwitchOnDisabled);
  // Silence from the master no longer faults a drive that is not operational.
  rig.loop.run_for(seconds(1));
  EXPECT_EQ(rig.left.power(), PowerState::kSwitchOnDisabled);
  EXPECT_EQ(rig.left.stats().emcy_sent, 0u);
}

TEST(DiffDriveMaster, CommandsAreClampedAndNonFiniteMeansZero) {
  MotorRig rig;
  ASSERT_TRUE(rig.bring_up());
  rig.drive(100.0, -100.0, seconds(2));
  EXPECT_NEAR(rig.true_left_radps(), 20.0, 0.01);
  EXPECT_NEAR(rig.true_right_radps(), -20.0, 0.01);
  rig.drive(NAN, INFINITY, seconds(2));
  EXPECT_NEAR(rig.true_left_radps(), 0.0, 1e-6);
  EXPECT_GT(rig.master.state().counters.bad_command, 0u);
}

TEST(DiffDriveMaster, InvalidOptionsAreRefused) {
  MotorRig rig;
  DiffDriveOptions o = TestMasterOptions();
  o.right_node_id = o.left_node_id;
  EXPECT_FALSE(o.Validate().ok());
  o = TestMasterOptions();
  o.geometry.wheel_radius_m = 0;
  EXPECT_FALSE(o.Validate().ok());
  o = TestMasterOptions();
  o.master_heartbeat = milliseconds(400);
  EXPECT_FALSE(o.Validate().ok());
  can::InProcessCanNetwork net(rig.clock);
  auto bus = net.connect("x");
  DiffDriveMaster m(*bus, o);
  EXPECT_FALSE(m.start().ok());
  EXPECT_TRUE(TestMasterOptions().Validate().ok());
}

TEST(DiffDriveMaster, ConfigurationFailsCleanlyOnANonCia402Device) {
  sim::SimDriveOptions not_a_drive;
  not_a_drive.device_type = 0x00000191;  // CiA 401 I/O module
  MotorRig rig(TestMasterOptions(), not_a_drive, {});
  ASSERT_TRUE(rig.master.start().ok());
  rig.drive(1.0, 1.0, seconds(2));
  const MotorState s = rig.master.state();
  EXPECT_GE(s.drives[0].config_failures, 1u);
  EXPECT_NE(s.drives[0].link, DriveLink::kOperational);
  EXPECT_NE(s.stop_reasons, 0u);
  EXPECT_EQ(rig.right.target_velocity(), 0);
  EXPECT_EQ(rig.left.mode(), 0) << "nothing written to a device that is not a CiA 402 drive";
}

}  // namespace
}  // namespace omninav::motor::testing
