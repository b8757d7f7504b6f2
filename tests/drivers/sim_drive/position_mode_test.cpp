// The simulated drive in CiA 402 profile position mode (the stereo pan head), driven with raw SDO
// frames: mode support, the set-point handshake, trapezoidal moves, software limits, halt,
// buffered and immediate set-points, faults.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/drivers/sim_drive/sim_drive_fixture.h"

namespace omninav::sim::testing {
namespace {

SimDriveOptions HeadOptions() {
  SimDriveOptions o;
  o.node_id = 3;
  o.profile_velocity = false;
  o.profile_position = true;
  return o;
}

class PositionModeTest : public SimDriveTest {
 protected:
  PositionModeTest() : SimDriveTest(HeadOptions()) {}

  // Mode 1, 2000 counts/s, 10000 counts/s^2 both ways, then up the ladder to operation enabled.
  void enable() {
    run(milliseconds(25));
    expect_ok_write(od::kModesOfOperation, 0, 1, 1);
    expect_ok_write(od::kProfileVelocity, 0, 2000, 4);
    expect_ok_write(od::kProfileAcceleration, 0, 10000, 4);
    expect_ok_write(od::kProfileDeceleration, 0, 10000, 4);
    for (uint16_t c : {0x0006, 0x0007, 0x000F}) expect_ok_write(od::kControlword, 0, c, 2);
    ASSERT_EQ(drive_.power(), PowerState::kOperationEnabled);
  }
  // Target, then the rising edge of bit 4 (with `extra` bits), then bit 4 down again.
  void setpoint(int32_t target, uint16_t extra = cw::kChangeSetImmediately) {
    expect_ok_write(od::kTargetPosition, 0, static_cast<uint32_t>(target), 4);
    expect_ok_write(od::kControlword, 0, cw::kEnableOperation | cw::kNewSetpoint | extra, 2);
    EXPECT_NE(statusword() & sw::kSetpointAcknowledge, 0) << "set-point not acknowledged";
    expect_ok_write(od::kControlword, 0, cw::kEnableOperation | extra, 2);
    EXPECT_EQ(statusword() & sw::kSetpointAcknowledge, 0) << "acknowledge must follow bit 4 down";
  }
  uint16_t statusword() {
    auto r = read(od::kStatusword, 0);
    return r ? static_cast<uint16_t>(r->value) : 0xFFFF;
  }
  double position() const { return drive_.plant().counter_position(); }
};

TEST_F(SimDriveTest, AWheelDriveRefusesProfilePositionMode) {
  run(milliseconds(25));
  auto r = write(od::kModesOfOperation, 0, 1, 1);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, SdoMessage::Kind::kAbort);
  EXPECT_EQ(r->value, sdo_abort::kValueRange);
}

TEST_F(PositionModeTest, AHeadDriveTakesModeOneOnly) {
  run(milliseconds(25));
  auto r = write(od::kModesOfOperation, 0, 3, 1);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, SdoMessage::Kind::kAbort);
  expect_ok_write(od::kModesOfOperation, 0, 1, 1);
  EXPECT_EQ(drive_.mode(), 1);
}

TEST_F(PositionModeTest, NoMotionUntilASetpointIsGiven) {
  enable();
  expect_ok_write(od::kTargetPosition, 0, 5000, 4);  // written, but no bit-4 edge
  run(milliseconds(500));
  EXPECT_EQ(position(), 0.0);
  EXPECT_FALSE(drive_.has_position_setpoint());
  EXPECT_NE(statusword() & sw::kTargetReached, 0);
}

TEST_F(PositionModeTest, TrapezoidalMoveToTheTarget) {
  enable();
  setpoint(5000);
  EXPECT_EQ(statusword() & sw::kTargetReached, 0);
  // 0.2 s speeding up (200 counts), 2.3 s at 2000 counts/s, 0.2 s slowing down: 2.7 s in all.
  run(milliseconds(200));
  EXPECT_NEAR(drive_.plant().velocity(), 2000.0, 1e-6);
  EXPECT_NEAR(position(), 200.0, 1.0);
  double peak = 0;
  for (int i = 0; i < 2400; ++i) {
    run(milliseconds(1));
    peak = std::max(peak, std::abs(drive_.plant().velocity()));
  }
  EXPECT_LE(peak, 2000.0 + 1e-6);
  EXPECT_GT(position(), 4800.0);
  EXPECT_LT(position(), 5000.0);
  EXPECT_EQ(statusword() & sw::kTargetReached, 0);
  run(milliseconds(150));
  EXPECT_EQ(position(), 5000.0) << "held exactly on the target";
  EXPECT_EQ(drive_.plant().velocity(), 0.0);
  const uint16_t s = statusword();
  EXPECT_NE(s & sw::kTargetReached, 0);
  EXPECT_EQ(s & sw::kInternalLimit, 0);
  auto p = read(od::kPositionActual, 0);
  ASSERT_TRUE(p);
  EXPECT_EQ(static_cast<int32_t>(p->value), 5000);
  // Relative: 1000 more.
  setpoint(1000, cw::kChangeSetImmediately | cw::kRelative);
  run(milliseconds(1500));
  EXPECT_EQ(position(), 6000.0);
}

TEST_F(PositionModeTest, TargetsBeyondTheSoftwareLimitsAreClamped) {
  enable();
  expect_ok_write(od::kSoftwarePositionLimit, 1, static_cast<uint32_t>(-1000), 4);
  expect_ok_write(od::kSoftwarePositionLimit, 2, 1000, 4);
  setpoint(5000);
  EXPECT_EQ(drive_.position_target(), 1000.0);
  run(milliseconds(1500));
  EXPECT_EQ(position(), 1000.0);
  uint16_t s = statusword();
  EXPECT_NE(s & sw::kInternalLimit, 0);
  EXPECT_NE(s & sw::kTargetReached, 0);
  setpoint(-400);
  run(milliseconds(1500));
  EXPECT_EQ(position(), -400.0);
  s = statusword();
  EXPECT_EQ(s & sw::kInternalLimit, 0) << "a target within the limits clears bit 11";
}

TEST_F(PositionModeTest, HaltStopsTheMoveAndReleasingItResumes) {
  enable();
  setpoint(4000);
  run(milliseconds(1000));
  const uint16_t halt = cw::kEnableOperation | cw::kChangeSetImmediately | cw::kHalt;
  expect_ok_write(od::kControlword, 0, halt, 2);
  run(milliseconds(300));  // 2000 counts/s at 10000 counts/s^2: 0.2 s
  EXPECT_EQ(drive_.plant().velocity(), 0.0);
  const double stopped_at = position();
  EXPECT_LT(stopped_at, 4000.0);
  run(milliseconds(300));
  EXPECT_EQ(position(), stopped_at);
  EXPECT_NE(statusword() & sw::kTargetReached, 0) << "halted and standing";
  EXPECT_EQ(drive_.power(), PowerState::kOperationEnabled);
  expect_ok_write(od::kControlword, 0, cw::kEnableOperation | cw::kChangeSetImmediately, 2);
  run(milliseconds(2000));
  EXPECT_EQ(position(), 4000.0);
}

TEST_F(PositionModeTest, BufferedSetpointWaitsImmediateOneReverses) {
  enable();
  setpoint(3000, 0);
  run(milliseconds(500));
  setpoint(0, 0);  // buffered: first 3000, then back to 0
  EXPECT_EQ(drive_.position_target(), 3000.0);
  run(milliseconds(1500));
  EXPECT_GT(position(), 2500.0);
  run(milliseconds(2000));
  EXPECT_EQ(position(), 0.0);
  // Immediate: reverses mid-move.
  setpoint(3000);
  run(milliseconds(800));
  const double there = position();
  setpoint(-500);
  EXPECT_EQ(drive_.position_target(), -500.0);
  double highest = there;
  for (int i = 0; i < 3000; ++i) {
    run(milliseconds(1));
    highest = std::max(highest, position());
  }
  EXPECT_LT(highest, 3000.0) << "did not go on to the old target";
  EXPECT_EQ(position(), -500.0);
}

TEST_F(PositionModeTest, FaultStopsTheMoveAndReenableDoesNotResumeIt) {
  enable();
  setpoint(5000);
  run(milliseconds(1000));
  drive_.inject_fault(emcy::kOverCurrent, clock_.now());
  run(milliseconds(200));
  EXPECT_EQ(drive_.power(), PowerState::kFault);
  EXPECT_EQ(drive_.plant().velocity(), 0.0);
  const double stopped_at = position();
  for (uint16_t c : {0x0000, 0x0080, 0x0006, 0x0007, 0x000F})
    expect_ok_write(od::kControlword, 0, c, 2);
  ASSERT_EQ(drive_.power(), PowerState::kOperationEnabled);
  run(milliseconds(500));
  EXPECT_EQ(position(), stopped_at) << "no motion without a new set-point after a fault";
  setpoint(0);
  run(milliseconds(3000));
  EXPECT_EQ(position(), 0.0);
}

}  // namespace
}  // namespace omninav::sim::testing
