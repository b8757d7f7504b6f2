// CheckCia402Trace on its own: it must fail a trace without the NMT reset that starts a node's
// bring-up, accept the reset broadcast (node 0) as well as addressed, and — the motor HIL flake —
// it must catch a master that configured a node on a boot-up it saw before its first step (so no
// reset was ever sent to that node).
#include "tests/drivers/motor/bus_trace_check.h"

#include <gtest/gtest.h>

#include <string>

#include "drivers/motor/canopen_frames.h"
#include "tests/drivers/motor/motor_rig.h"

namespace omninav::motor::testing {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

bool IsNmtReset(const can::CanFrameEvent& e, uint8_t node) {
  return !e.is_error() && e.id() == cob::kNmt && e.frame.len == 2 && e.frame.data[0] == 0x81 &&
         e.frame.data[1] == node;
}

bool Reports(const TraceReport& r, const std::string& text) {
  for (const auto& f : r.failures)
    if (f == text) return true;
  return false;
}

// The head on node 3 and the wheels, brought up in the usual order, checked as the HIL test does.
TraceExpectations HeadExpectations() {
  TraceExpectations want;
  want.drive_nodes = {};
  want.position_nodes = {3};
  want.expect_motion = false;
  return want;
}

std::vector<can::CanFrameEvent> GoodHeadTrace() {
  MotorRig rig(TestHeadOptions());
  EXPECT_TRUE(rig.bring_up());
  rig.loop.run_for(milliseconds(300),
                   [&](Timestamp now) { rig.master.set_wheel_velocities(0, 0, now); });
  EXPECT_EQ(rig.head->power(), PowerState::kOperationEnabled);
  return rig.trace;
}

TEST(Cia402TraceCheck, FailsWhenTheNmtResetIsMissing) {
  const std::vector<can::CanFrameEvent> good = GoodHeadTrace();
  ASSERT_TRUE(CheckCia402Trace(good, HeadExpectations()).ok())
      << CheckCia402Trace(good, HeadExpectations()).summary();
  std::vector<can::CanFrameEvent> no_reset;
  size_t removed = 0;
  for (const auto& e : good) {
    if (IsNmtReset(e, 3) || IsNmtReset(e, 0))
      ++removed;
    else
      no_reset.push_back(e);
  }
  ASSERT_GT(removed, 0u);
  const TraceReport r = CheckCia402Trace(no_reset, HeadExpectations());
  EXPECT_TRUE(Reports(r, "node 3: no NMT reset node")) << r.summary();
}

TEST(Cia402TraceCheck, AcceptsABroadcastNmtReset) {
  std::vector<can::CanFrameEvent> trace = GoodHeadTrace();
  size_t changed = 0;
  for (auto& e : trace)
    if (IsNmtReset(e, 3)) {
      e.frame.data[1] = 0;  // "all nodes" instead of node 3
      ++changed;
    }
  ASSERT_GT(changed, 0u);
  const TraceReport r = CheckCia402Trace(trace, HeadExpectations());
  EXPECT_TRUE(r.ok()) << r.summary();
}

// What happened in the HIL VM: the harness opened the master's socket when the simdrives had
// written their status files, which each does at its first loop — 20 ms before its power-on
// boot-up. When the pan head's boot-up fell between the master's start() and its first step(),
// the master configured node 3 on that boot-up (as CANopen allows: a node that announces boot-up
// is in pre-operational with its defaults) and never reset it; the trace rightly has no reset.
TEST(Cia402TraceCheck, CatchesABootUpThatReachedTheMasterBeforeItsFirstStep) {
  MotorRig rig(TestHeadOptions());
  rig.master_alive = false;  // the master's thread has not run yet; its queue fills
  rig.loop.run_for(milliseconds(30));
  ASSERT_EQ(rig.head->stats().boots, 1u);
  rig.master.process_bus();  // not started: the wheels' and the head's boot-ups are dropped
  // The head is the late one: its power-on boot-up comes after the master's socket exists.
  rig.head->reboot(rig.clock.now());
  rig.loop.run_for(milliseconds(30));
  ASSERT_EQ(rig.head->stats().boots, 2u);
  // Started, then frames before the first step — the order of the HIL test's run_until().
  ASSERT_TRUE(rig.master.start().ok());
  rig.master.process_bus();
  rig.master_alive = true;
  rig.loop.run_for(seconds(1), [&](Timestamp now) { rig.master.set_wheel_velocities(0, 0, now); });
  EXPECT_EQ(rig.head->power(), PowerState::kOperationEnabled) << "the head came up anyway";
  EXPECT_EQ(rig.master.state().head_drive.configurations, 1u);
  size_t head_resets = 0;
  for (const auto& e : rig.trace) head_resets += IsNmtReset(e, 3) || IsNmtReset(e, 0);
  EXPECT_EQ(head_resets, 0u);
  const TraceReport head = CheckCia402Trace(rig.trace, HeadExpectations());
  EXPECT_TRUE(Reports(head, "node 3: no NMT reset node")) << head.summary();
  TraceExpectations wheels;
  wheels.expect_motion = false;
  const TraceReport w = CheckCia402Trace(rig.trace, wheels);
  EXPECT_TRUE(w.ok()) << "the wheels' boot-ups were not seen: reset first\n" << w.summary();
}

}  // namespace
}  // namespace omninav::motor::testing
