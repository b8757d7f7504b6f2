// Bad CAN input never crashes the master or moves a wheel, and each kind is counted.
#include <gtest/gtest.h>

#include <random>

#include "drivers/motor/canopen_frames.h"
#include "tests/drivers/motor/motor_rig.h"

namespace omninav::motor::testing {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

can_frame F(uint32_t id, std::initializer_list<uint8_t> bytes) {
  can_frame f{};
  f.can_id = id;
  f.len = static_cast<uint8_t>(bytes.size());
  size_t i = 0;
  for (uint8_t b : bytes) f.data[i++] = b;
  return f;
}

struct BadCase {
  const char* what;
  can_frame frame;
  uint64_t MasterCounters::*counter;
};

TEST(BadFrames, EachKindIsCountedAndChangesNothing) {
  const BadCase cases[] = {
      {"unknown id", F(0x123, {1, 2, 3, 4, 5, 6, 7, 8}), &MasterCounters::bad_unknown_id},
      {"unknown node", F(0x185, {0x37, 0x06, 0x03}), &MasterCounters::bad_unknown_id},
      {"SYNC from someone else", F(0x080, {}), &MasterCounters::bad_unknown_id},
      {"TPDO1 short", F(0x181, {0x37, 0x06}), &MasterCounters::bad_dlc},
      {"TPDO1 long", F(0x181, {0x08, 0x00, 0x03, 0x00}), &MasterCounters::bad_dlc},
      {"TPDO2 short", F(0x281, {0, 0, 0, 0}), &MasterCounters::bad_dlc},
      {"heartbeat empty", F(0x701, {}), &MasterCounters::bad_dlc},
      {"heartbeat bad state", F(0x701, {0x42}), &MasterCounters::bad_heartbeat},
      {"EMCY short", F(0x081, {0x10, 0x00, 0x01}), &MasterCounters::bad_dlc},
      {"SDO short", F(0x581, {0x60, 0x00}), &MasterCounters::bad_sdo},
      {"SDO bad specifier", F(0x581, {0xFF, 0, 0, 0, 0, 0, 0, 0}), &MasterCounters::bad_sdo},
      {"SDO nobody asked", F(0x581, {0x60, 0x40, 0x60, 0, 0, 0, 0, 0}),
       &MasterCounters::unexpected_sdo},
      {"RTR", F(0x181 | CAN_RTR_FLAG, {}), &MasterCounters::bad_frame_format},
      {"extended id", F(0x181 | CAN_EFF_FLAG, {0x37, 0x06, 0x03}),
       &MasterCounters::bad_frame_format},
  };
  MotorRig rig;
  auto rogue = rig.net.connect("rogue");
  ASSERT_TRUE(rig.bring_up());
  rig.drive(3.0, 3.0, seconds(1));
  for (const BadCase& c : cases) {
    const MotorState before = rig.master.state();
    for (int i = 0; i < 100; ++i) {
      ASSERT_EQ(rogue->send(c.frame), 0);
      rig.drive(3.0, 3.0, milliseconds(1));
    }
    const MotorState after = rig.master.state();
    EXPECT_EQ(after.counters.*c.counter - before.counters.*c.counter, 100u) << c.what;
    EXPECT_EQ(after.stop_reasons, 0u) << c.what;
    EXPECT_NEAR(rig.true_left_radps(), 3.0, 1e-3) << c.what;   // target quantised to counts/s
    EXPECT_NEAR(rig.true_right_radps(), 3.0, 1e-3) << c.what;  // target quantised to counts/s
    EXPECT_EQ(after.drives[0].configurations, 1u) << c.what;
  }
}

TEST(BadFrames, EmcyFloodIsCountedNotActedOn) {
  MotorRig rig;
  auto rogue = rig.net.connect("rogue");
  ASSERT_TRUE(rig.bring_up());
  rig.drive(3.0, 3.0, seconds(1));
  for (int i = 0; i < 2000; ++i) {
    ASSERT_EQ(rogue->send(EncodeEmcy(1, static_cast<uint16_t>(0x1000 + (i % 7)), 0x01)), 0);
    if (i % 10 == 0) rig.drive(3.0, 3.0, milliseconds(1));
  }
  rig.drive(3.0, 3.0, milliseconds(10));
  EXPECT_EQ(rig.master.state().counters.emcy_received, 2000u);
  // The statusword, not an EMCY, decides a fault: the wheels keep their speed.
  EXPECT_EQ(rig.master.state().stop_reasons, 0u);
  EXPECT_NEAR(rig.true_left_radps(), 3.0, 1e-3);
}

TEST(BadFrames, RandomFramesNeverProduceAnUncommandedVelocity) {
  MotorRig rig;
  auto rogue = rig.net.connect("rogue");
  ASSERT_TRUE(rig.bring_up());
  const int32_t commanded =
      static_cast<int32_t>(std::lround(rig.master.options().geometry.radps_to_counts_per_s(2.0)));
  std::mt19937 rng(1234);
  const uint32_t functions[] = {0x080, 0x180, 0x280, 0x580, 0x700};
  size_t checked = 0;
  for (int tick = 0; tick < 3000; ++tick) {
    for (int k = 0; k < 3; ++k) {
      can_frame f{};
      // Mostly the master's own identifiers (nodes 1, 2 and neighbours), so frames get parsed.
      f.can_id = functions[rng() % 5] + 1 + rng() % 3;
      f.len = static_cast<uint8_t>(rng() % 9);
      for (auto& b : f.data) b = static_cast<uint8_t>(rng());
      // Not frames a real drive could legitimately send about its own state: those would be
      // obeyed (a fault statusword stops the wheels, which is the point).
      if (((f.can_id & 0x780) == 0x180 || (f.can_id & 0x780) == 0x700) && (f.can_id & 0x7F) <= 2)
        continue;
      if ((f.can_id & 0x780) == 0x280 && (f.can_id & 0x7F) <= 2 && f.len == 8) continue;
      ASSERT_EQ(rogue->send(f), 0);
    }
    const size_t from = rig.trace.size();
    rig.drive(2.0, 2.0, milliseconds(1));
    for (size_t i = from; i < rig.trace.size(); ++i) {
      const auto& e = rig.trace[i];
      if ((e.id() == cob::kRpdo1 + 1 || e.id() == cob::kRpdo1 + 2) && e.frame.len == 6) {
        const int32_t v = GetI32(e.frame.data + 2);
        EXPECT_TRUE(v == 0 || v == commanded || v == -commanded) << v;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 500u);
  EXPECT_EQ(rig.master.state().phase, MasterPhase::kRunning);
  EXPECT_NEAR(rig.true_left_radps(), 2.0, 1e-3);
}

TEST(BadFrames, RandomFramesNeverSendThePanHeadToAnUncommandedTarget) {
  MotorRig rig(TestHeadOptions());
  auto rogue = rig.net.connect("rogue");
  ASSERT_TRUE(rig.bring_up());
  const PanHeadOptions& h = rig.master.options().head;
  const int32_t commanded = h.rad_to_counts(0.7);
  std::mt19937 rng(4321);
  const uint32_t functions[] = {0x080, 0x180, 0x280, 0x580, 0x700};
  size_t checked = 0;
  for (int tick = 0; tick < 3000; ++tick) {
    for (int k = 0; k < 3; ++k) {
      can_frame f{};
      f.can_id =
          functions[rng() % 5] + 1 + rng() % 4;  // nodes 1..4: the wheels, the head, a stranger
      f.len = static_cast<uint8_t>(rng() % 9);
      for (auto& b : f.data) b = static_cast<uint8_t>(rng());
      // As above: no frames a real node could send about its own state.
      const uint32_t fn = f.can_id & 0x780, node = f.can_id & 0x7F;
      if ((fn == 0x180 || fn == 0x700) && node <= 3) continue;
      if (fn == 0x280 && node <= 3 && f.len == 8) continue;
      ASSERT_EQ(rogue->send(f), 0);
    }
    const size_t from = rig.trace.size();
    rig.loop.run_for(milliseconds(1), [&](Timestamp now) {
      rig.master.set_wheel_velocities(0, 0, now);
      rig.master.set_pan_target(0.7, now);
    });
    for (size_t i = from; i < rig.trace.size(); ++i) {
      const auto& e = rig.trace[i];
      if (e.id() == cob::kRpdo1 + 3 && e.frame.len == 6) {
        const int32_t target = GetI32(e.frame.data + 2);
        EXPECT_TRUE(target == 0 || target == commanded) << target;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 250u);
  EXPECT_EQ(rig.master.state().phase, MasterPhase::kRunning);
  EXPECT_NEAR(h.counts_to_rad(rig.head->plant().counter_position()), 0.7, h.counts_to_rad(1));
}

}  // namespace
}  // namespace omninav::motor::testing
