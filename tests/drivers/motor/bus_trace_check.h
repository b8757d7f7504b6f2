// Checks a recorded CAN trace (from the in-process bus's tap, or a `candump -L` log from the HIL
// VM) for the CiA 402 bring-up and run sequence: NMT reset -> boot-up -> SDO configuration
// answered -> NMT start -> SYNC at the configured period -> the enable ladder (controlwords
// 0x0006, 0x0007, 0x000F confirmed by the statusword) -> RPDOs with velocity -> heartbeats both
// ways. Nodes in profile position mode (the pan head) must have mode 1 written and, instead of a
// velocity, show the set-point handshake: RPDO with controlword bit 4 -> TPDO1 with statusword
// bit 12 -> RPDO with bit 4 down. Test support shared by the unit and the HIL tests.
#pragma once

#include <string>
#include <vector>

#include "drivers/base/time.h"
#include "drivers/can/can_bus.h"

namespace omninav::motor::testing {

struct TraceExpectations {
  std::vector<uint8_t> drive_nodes = {1, 2};  // profile velocity (wheels)
  std::vector<uint8_t> position_nodes = {};   // profile position (pan head)
  uint8_t master_node = 0x7F;
  Duration sync_period{std::chrono::milliseconds(10)};
  double sync_period_tolerance = 0.2;  // median within 20 %
  Duration master_heartbeat{std::chrono::milliseconds(100)};
  bool expect_motion = true;  // some RPDO after the ladder carries a non-zero velocity
};

struct TraceReport {
  std::vector<std::string> failures;
  double sync_median_ms = 0;
  double sync_p99_ms = 0;
  size_t sync_count = 0;
  bool ok() const { return failures.empty(); }
  std::string summary() const;
};

TraceReport CheckCia402Trace(const std::vector<can::CanFrameEvent>& trace,
                             const TraceExpectations& want);

}  // namespace omninav::motor::testing
