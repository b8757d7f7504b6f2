// CanBus: the one interface through which the CiA 402 master and the simulated drives speak.
//
// Implementations: SocketCanBus (AF_CAN/CAN_RAW on a real or virtual interface), the endpoints of
// an InProcessCanNetwork (unit tests and the simulation mode), and FaultyCanBus (a wrapper that
// drops, delays and duplicates frames and injects error frames and ENOBUFS). All carry the kernel's
// `struct can_frame` (classic CAN, DLC <= 8).
//
// Every call is non-blocking except wait(). Errors are -errno, never exceptions.
//
// Thread-safety: one CanBus object belongs to one thread (the CAN thread in the daemon, the
// stepper in the simulation). Different endpoints of an InProcessCanNetwork may live on different
// threads.
#pragma once

#include <linux/can.h>
#include <linux/can/error.h>

#include <cstdint>

#include "drivers/base/time.h"

namespace omninav::can {

// A received data frame or a CAN error event. Error events are what the kernel reports with
// CAN_ERR_FLAG set in can_id (bus-off, error passive, controller restarted, ...).
struct CanFrameEvent {
  can_frame frame{};
  // Receive time on the monotonic (or simulated) time line: the kernel's receive timestamp for
  // SocketCAN, the send time on the simulated bus.
  Timestamp timestamp{0};

  bool is_error() const { return (frame.can_id & CAN_ERR_FLAG) != 0; }
  bool is_rtr() const { return (frame.can_id & CAN_RTR_FLAG) != 0; }
  bool is_extended() const { return (frame.can_id & CAN_EFF_FLAG) != 0; }
  // The 11-bit identifier of a standard data frame.
  uint32_t id() const { return frame.can_id & CAN_SFF_MASK; }
};

// What an error event means for the bus (decoded from the CAN_ERR_* classes and data bytes).
struct CanErrorInfo {
  bool bus_off = false;
  bool error_passive = false;  // RX or TX error counter above 127
  bool error_warning = false;  // above 96
  bool restarted = false;      // controller restarted after bus-off
  bool tx_timeout = false;
  bool lost_arbitration = false;
  bool protocol_violation = false;
  bool no_ack = false;
  bool rx_overflow = false;
};
CanErrorInfo DecodeError(const can_frame& error_frame);
// An error frame as a kernel CAN driver would deliver it (for injection by simulators).
can_frame MakeErrorFrame(uint32_t error_class, uint8_t controller_status = 0);

// Counters of one bus endpoint; monotonic for the endpoint's life.
struct CanBusStats {
  uint64_t tx_frames = 0;
  uint64_t rx_frames = 0;
  uint64_t rx_error_events = 0;
  uint64_t tx_enobufs_retries = 0;  // sends retried because the TX queue was full
  uint64_t tx_failed = 0;           // sends that gave up (budget exhausted, interface down)
  uint64_t rx_overflows = 0;        // frames lost because the receive queue was full
  uint64_t reopens = 0;             // SocketCAN: socket re-created after the interface came back
};

class CanBus {
 public:
  virtual ~CanBus() = default;

  // Queues one frame for transmission. 0 on success; -ENOBUFS when the TX queue stayed full for
  // the whole retry budget; -ENETDOWN while the interface is down; -EINVAL for DLC > 8.
  virtual int send(const can_frame& frame) = 0;
  // Takes the next received frame or error event. 1 if `out` was filled, 0 if nothing is pending,
  // -errno on failure (the endpoint keeps working: a later call may succeed).
  virtual int receive(CanFrameEvent* out) = 0;
  // Blocks up to `timeout` (real time) until receive() would return something. >0 readable,
  // 0 on timeout, -errno. The simulation never calls it: it polls receive() in lockstep.
  virtual int wait(Duration timeout) = 0;
  // A file descriptor that becomes readable when receive() has something, for epoll; -1 if none.
  // It may change after the backend re-opened itself: compare fd_generation() to re-register.
  virtual int fd() const = 0;
  virtual uint64_t fd_generation() const { return 0; }
  virtual CanBusStats stats() const = 0;
};

// Frame helpers. Payload bytes are little-endian (CANopen).
can_frame MakeFrame(uint32_t id, const uint8_t* data, uint8_t dlc);
inline bool IsValidClassicDlc(uint8_t dlc) {
  return dlc <= CAN_MAX_DLEN;
}

}  // namespace omninav::can
