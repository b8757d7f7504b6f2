// The `candump -L` log format ("(1700000000.123456) vcan0 123#DEADBEEF"), the natural record of a
// bus: can-utils write and replay it, and the HIL tests check a run's frame sequence from it.
//
// Thread-safety: pure functions.
#pragma once

#include <string>
#include <string_view>

#include "drivers/base/status.h"
#include "drivers/can/can_bus.h"

namespace omninav::can {

struct CandumpRecord {
  CanFrameEvent event;  // timestamp: the log's seconds as nanoseconds
  std::string interface;
};

// One line, without the newline. Error frames and extended ids use 8 hex digits, as candump does.
std::string FormatCandumpLine(const CanFrameEvent& ev, std::string_view interface);
// Parses one line; classic CAN data, RTR and error frames. Malformed lines are errors.
Result<CandumpRecord> ParseCandumpLine(std::string_view line);

}  // namespace omninav::can
