// The simulated drive as a CANopen peer, poked with raw frames the way can-utils would.
#include "drivers/sim/drive/sim_drive.h"

#include <gtest/gtest.h>

#include <optional>

#include "drivers/can/in_process_bus.h"
#include "drivers/motor/canopen_frames.h"
#include "drivers/sim/drive/wheel_plant.h"
#include "tests/drivers/sim_drive/sim_drive_fixture.h"

namespace omninav::sim::testing {
namespace {

TEST_F(SimDriveTest, BootsIntoPreOperationalWithABootUpMessage) {
  EXPECT_TRUE(take().empty());
  run(milliseconds(25));
  auto frames = take();
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].id(), 0x703u);
  EXPECT_EQ(frames[0].frame.data[0], 0x00);
  EXPECT_EQ(drive_.nmt(), NmtState::kPreOperational);
  EXPECT_EQ(drive_.power(), PowerState::kSwitchOnDisabled);
}

TEST_F(SimDriveTest, SdoReadsWritesAndAborts) {
  run(milliseconds(25));
  auto r = read(od::kDeviceType, 0);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, SdoMessage::Kind::kUploadResponse);
  EXPECT_EQ(r->value & 0xFFFF, 402u);
  EXPECT_EQ(r->size, 4);

  r = read(0x2345, 0);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, SdoMessage::Kind::kAbort);
  EXPECT_EQ(r->value, 0x06020000u);  // object does not exist

  r = write(od::kStatusword, 0, 0x1234, 2);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, SdoMessage::Kind::kAbort);
  EXPECT_EQ(r->value, 0x06010002u);  // read-only

  r = read(od::kProducerHeartbeat, 7);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, SdoMessage::Kind::kAbort);
  EXPECT_EQ(r->value, 0x06090011u);  // sub-index does not exist

  r = write(od::kProducerHeartbeat, 0, 100, 4);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->value, 0x06070010u);  // length mismatch (u16 object)

  r = write(od::kModesOfOperation, 0, 7, 1);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->value, 0x06090030u);  // unsupported mode

  // A valid PDO's mapping cannot change.
  r = write(od::kTpdo1Map, 0, 0, 1);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->value, 0x08000022u);

  // A bad command specifier gets an abort, a short frame nothing.
  take();
  tx(MakeFrameBytes(0x603, {0xE0, 0, 0x10, 0, 0, 0, 0, 0}));
  auto frames = take();
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(GetU32(frames[0].frame.data + 4), 0x05040001u);
  tx(MakeFrameBytes(0x603, {0x40, 0x00, 0x10}));
  EXPECT_TRUE(take().empty());

  expect_ok_write(od::kProducerHeartbeat, 0, 50, 2);
  r = read(od::kProducerHeartbeat, 0);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->value, 50u);
  EXPECT_EQ(r->size, 2);
}

TEST_F(SimDriveTest, HeartbeatProducerAndNmtStates) {
  run(milliseconds(25));
  expect_ok_write(od::kProducerHeartbeat, 0, 20, 2);
  take();
  run(milliseconds(100));
  auto frames = take();
  size_t beats = 0;
  for (const auto& f : frames)
    if (f.id() == 0x703 && f.frame.data[0] == 0x7F) ++beats;
  EXPECT_GE(beats, 4u);
  EXPECT_LE(beats, 6u);
  tx(EncodeNmt(NmtCommand::kStart, 0));  // all nodes
  EXPECT_EQ(drive_.nmt(), NmtState::kOperational);
  tx(EncodeNmt(NmtCommand::kStop, 3));
  EXPECT_EQ(drive_.nmt(), NmtState::kStopped);
  // No SDO in stopped.
  EXPECT_FALSE(read(od::kDeviceType, 0));
  tx(EncodeNmt(NmtCommand::kStart, 4));  // someone else
  EXPECT_EQ(drive_.nmt(), NmtState::kStopped);
  tx(EncodeNmt(NmtCommand::kResetNode, 3));
  run(milliseconds(10));
  EXPECT_EQ(drive_.nmt(), NmtState::kPreOperational);
  EXPECT_EQ(drive_.od().get(od::kProducerHeartbeat, 0), 0u) << "reset restores defaults";
  EXPECT_EQ(drive_.stats().boots, 2u);
}

TEST_F(SimDriveTest, PowerStateMachineAndMotionOnlyWhenEnabled) {
  run(milliseconds(25));
  expect_ok_write(od::kModesOfOperation, 0, 3, 1);
  expect_ok_write(od::kProfileAcceleration, 0, 10000, 4);
  expect_ok_write(od::kProfileDeceleration, 0, 10000, 4);
  expect_ok_write(od::kTargetVelocity, 0, 2000, 4);
  run(milliseconds(100));
  EXPECT_EQ(drive_.plant().velocity(), 0.0) << "no motion before operation enabled";
  expect_ok_write(od::kControlword, 0, 0x000F, 2);  // skipping the ladder does nothing
  EXPECT_EQ(drive_.power(), PowerState::kSwitchOnDisabled);
  expect_ok_write(od::kControlword, 0, 0x0006, 2);
  EXPECT_EQ(drive_.power(), PowerState::kReadyToSwitchOn);
  expect_ok_write(od::kControlword, 0, 0x0007, 2);
  EXPECT_EQ(drive_.power(), PowerState::kSwitchedOn);
  expect_ok_write(od::kControlword, 0, 0x000F, 2);
  EXPECT_EQ(drive_.power(), PowerState::kOperationEnabled);
  run(milliseconds(300));
  EXPECT_NEAR(drive_.plant().velocity(), 2000.0, 1e-6);  // 0.2 s ramp at 10000 counts/s^2
  // Halt: decelerate, stay enabled.
  expect_ok_write(od::kControlword, 0, 0x010F, 2);
  run(milliseconds(300));
  EXPECT_NEAR(drive_.plant().velocity(), 0.0, 1e-6);
  EXPECT_EQ(drive_.power(), PowerState::kOperationEnabled);
  expect_ok_write(od::kControlword, 0, 0x000F, 2);
  run(milliseconds(300));
  // Quick stop: ramp with 0x6085 (0 = the physical limit) then switch-on disabled.
  expect_ok_write(od::kControlword, 0, 0x0002, 2);
  EXPECT_EQ(drive_.power(), PowerState::kQuickStopActive);
  run(milliseconds(50));
  EXPECT_EQ(drive_.power(), PowerState::kSwitchOnDisabled);
  EXPECT_NEAR(drive_.plant().velocity(), 0.0, 1e-6);
}

TEST_F(SimDriveTest, FaultNeedsARisingEdgeOfBit7) {
  run(milliseconds(25));
  take();
  drive_.inject_fault(emcy::kOverCurrent, clock_.now());
  auto frames = take();
  ASSERT_FALSE(frames.empty());
  EXPECT_EQ(frames[0].id(), 0x083u);
  EXPECT_EQ(GetU16(frames[0].frame.data), emcy::kOverCurrent);
  run(milliseconds(5));
  EXPECT_EQ(drive_.power(), PowerState::kFault);
  take();
  SdoMessage reset;
  reset.kind = SdoMessage::Kind::kDownloadRequest;
  reset.index = od::kControlword;
  reset.value = 0x0080;  // the edge from 0
  reset.size = 2;
  tx(EncodeSdo(3, reset));
  EXPECT_EQ(drive_.power(), PowerState::kSwitchOnDisabled);
  bool cleared = false;
  for (const auto& f : take()) cleared |= f.id() == 0x083 && GetU16(f.frame.data) == 0;
  EXPECT_TRUE(cleared) << "EMCY 0x0000 announces the reset";
  EXPECT_EQ(drive_.stats().fault_resets, 1u);
  drive_.inject_fault(emcy::kOverCurrent, clock_.now());
  run(milliseconds(5));
  expect_ok_write(od::kControlword, 0, 0x0080, 2);  // bit 7 was already high: no edge
  EXPECT_EQ(drive_.power(), PowerState::kFault);
}

TEST_F(SimDriveTest, HeartbeatConsumerFaultsWhenTheMasterGoesSilent) {
  run(milliseconds(25));
  expect_ok_write(od::kConsumerHeartbeat, 1, (0x7Fu << 16) | 100u, 4);
  tx(EncodeNmt(NmtCommand::kStart, 3));
  // Not armed until the first heartbeat.
  run(milliseconds(300));
  EXPECT_EQ(drive_.stats().consumer_timeouts, 0u);
  for (int i = 0; i < 5; ++i) {
    tx(EncodeHeartbeat(0x7F, NmtState::kOperational));
    run(milliseconds(50));
  }
  EXPECT_EQ(drive_.stats().consumer_timeouts, 0u);
  take();
  run(milliseconds(60));
  EXPECT_EQ(drive_.stats().consumer_timeouts, 1u);
  EXPECT_EQ(drive_.power(), PowerState::kFault);
  bool emcy = false;
  for (const auto& f : take()) emcy |= f.id() == 0x083 && GetU16(f.frame.data) == 0x8130;
  EXPECT_TRUE(emcy);
}

TEST_F(SimDriveTest, RpdoWithWrongLengthIsRefusedWithEmcy) {
  run(milliseconds(25));
  tx(EncodeNmt(NmtCommand::kStart, 3));
  take();
  // Vendor default RPDO1 maps the controlword only (2 bytes).
  tx(MakeFrameBytes(0x203, {0x06}));
  EXPECT_EQ(drive_.stats().rpdo_bad_length, 1u);
  bool emcy = false;
  for (const auto& f : take()) emcy |= f.id() == 0x083 && GetU16(f.frame.data) == 0x8210;
  EXPECT_TRUE(emcy);
  // Synchronous? The default is type 255: applied at once.
  tx(MakeFrameBytes(0x203, {0x06, 0x00}));
  EXPECT_EQ(drive_.power(), PowerState::kReadyToSwitchOn);
}

TEST_F(SimDriveTest, DeadAndRebootedNodes) {
  run(milliseconds(25));
  take();
  drive_.kill(clock_.now());
  tx(EncodeNmt(NmtCommand::kResetNode, 3));
  run(milliseconds(100));
  EXPECT_TRUE(take().empty());
  drive_.reboot(clock_.now());
  run(milliseconds(25));
  auto frames = take();
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].id(), 0x703u);
  EXPECT_EQ(frames[0].frame.data[0], 0x00);
}

TEST(WheelPlant, RampsIntegratesAndQuantises) {
  WheelPlantOptions o;
  o.max_accel_counts_per_s2 = 1000;
  WheelPlant p(o);
  p.command(100, 0, 0);
  p.advance(milliseconds(100));  // reaches 100 counts/s at exactly 0.1 s
  EXPECT_NEAR(p.velocity(), 100.0, 1e-9);
  EXPECT_NEAR(p.true_position_counts(), 5.0, 1e-9);
  p.advance(milliseconds(1000));
  EXPECT_NEAR(p.true_position_counts(), 105.0, 1e-9);
  EXPECT_EQ(p.position_counts(), 105);
  // Reversal: decelerate through zero and speed up the other way, in one interval.
  p.command(-100, 1000, 500);
  p.advance(milliseconds(1000));
  // 0.2 s down to 0 at 500 (10 counts), then 0.1 s up to -100 (-5) and 0.7 s at -100 (-70).
  EXPECT_NEAR(p.velocity(), -100.0, 1e-9);
  EXPECT_NEAR(p.true_position_counts(), 105.0 + 10.0 - 5.0 - 70.0, 1e-9);
  p.restart_counter();
  EXPECT_EQ(p.position_counts(), 0);
}

TEST(WheelPlant, WrapsAtInt32AndSlipShortensGroundTravel) {
  WheelPlantOptions o;
  o.initial_position_counts = 2147483647.0 - 10.0;
  o.slip_fraction = 0.1;
  WheelPlant p(o);
  p.command(1000, 1e9, 1e9);
  p.advance(milliseconds(100));
  EXPECT_LT(p.position_counts(), 0) << "wrapped past INT32_MAX";
  EXPECT_NEAR(p.ground_travel_counts(),
              0.9 * (p.true_position_counts() - o.initial_position_counts), 1e-6);
}

}  // namespace
}  // namespace omninav::sim::testing
