// libFuzzer target: arbitrary CAN frames into a running CiA 402 master and a simulated drive.
// Each input is a sequence of records [id_lo, id_hi|flags, len, data...]; between records the
// simulated time advances and the master steps, so timeouts and state changes are explored too.
// Invariant beyond "no crash / no UB": every RPDO the master sends carries either zero or the
// commanded velocity.
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "drivers/base/clock.h"
#include "drivers/base/log.h"
#include "drivers/can/in_process_bus.h"
#include "drivers/motor/canopen_frames.h"
#include "drivers/motor/diff_drive_master.h"
#include "drivers/sim/drive/sim_drive.h"

using namespace omninav;  // NOLINT

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  SetLogLevel(LogLevel::kErr);
  SimClock clock(Timestamp{std::chrono::seconds(1)});
  can::InProcessCanNetwork net(clock);
  auto mbus = net.connect("master");
  auto dbus = net.connect("drive");
  auto monitor = net.connect("monitor", {{0x201, CAN_SFF_MASK}, {0x202, CAN_SFF_MASK}});
  motor::DiffDriveOptions o;
  motor::DiffDriveMaster master(*mbus, o);
  sim::SimDriveOptions so;
  so.node_id = 1;
  sim::SimDrive drive(*dbus, so, clock.now());
  if (!master.start().ok()) std::abort();
  const int32_t commanded =
      static_cast<int32_t>(std::lround(o.geometry.radps_to_counts_per_s(1.0)));
  size_t i = 0;
  while (i + 3 <= size) {
    can::CanFrameEvent ev;
    ev.frame.can_id = static_cast<uint32_t>(data[i] | (data[i + 1] & 0x07) << 8);
    if (data[i + 1] & 0x80) ev.frame.can_id |= CAN_RTR_FLAG;
    if (data[i + 1] & 0x40) ev.frame.can_id |= CAN_ERR_FLAG;
    if (data[i + 1] & 0x20) ev.frame.can_id |= CAN_EFF_FLAG;
    ev.frame.len = data[i + 2] & 0x0F;  // up to 15: the parsers must reject > 8
    i += 3;
    const size_t n = std::min<size_t>(std::min<size_t>(ev.frame.len, 8), size - i);
    std::memcpy(ev.frame.data, data + i, n);
    i += n;
    clock.advance(std::chrono::milliseconds(1 + (ev.frame.data[0] & 7)));
    ev.timestamp = clock.now();
    master.on_frame(ev);
    drive.on_frame(ev);
    master.set_wheel_velocities(1.0, 1.0, clock.now());
    master.step(clock.now());
    drive.step(clock.now());
    master.process_bus();
    drive.process_bus();
    can::CanFrameEvent out;
    while (monitor->receive(&out) == 1) {
      if (out.frame.len != 6) std::abort();
      const int32_t v = motor::GetI32(out.frame.data + 2);
      if (v != 0 && v != commanded && v != -commanded) std::abort();
    }
  }
  return 0;
}
