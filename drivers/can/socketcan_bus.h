// SocketCanBus: CanBus over a Linux SocketCAN interface (can0, vcan0, ...), CAN_RAW.
//
// * The socket is SOCK_CLOEXEC | SOCK_NONBLOCK, bound to one interface, with CAN_RAW_FILTER for
//   the identifiers in use and CAN_RAW_ERR_FILTER (default CAN_ERR_MASK) so bus-off, error-passive
//   and restarted conditions arrive as error events.
// * Receive times are the kernel's (SO_TIMESTAMPNS). The kernel stamps CLOCK_REALTIME; they are
//   moved onto CLOCK_MONOTONIC with the offset between the two clocks at receive time, which is
//   exact unless the wall clock is stepped in between.
// * send() retries ENOBUFS (TX queue full, 10 frames by default) a bounded number of times with a
//   short sleep, then gives up with -ENOBUFS: a control loop must not block behind a jammed bus.
// * The interface going down is reported as -ENETDOWN; when it comes back (even deleted and
//   re-created with another ifindex) the socket is re-created and re-bound, at most once per
//   reopen_interval. fd() changes then; fd_generation() tells an epoll user to re-register.
//
// Thread-safety: one thread (the CAN thread).
#pragma once

#include <linux/can/raw.h>

#include <memory>
#include <string>
#include <vector>

#include "drivers/base/status.h"
#include "drivers/base/unique_fd.h"
#include "drivers/can/can_bus.h"

namespace omninav::can {

struct SocketCanOptions {
  std::string interface = "can0";
  std::vector<can_filter> filters;  // empty: every data frame
  uint32_t error_mask = CAN_ERR_MASK;
  int enobufs_retries = 5;
  Duration enobufs_retry_wait{std::chrono::microseconds(200)};
  Duration reopen_interval{std::chrono::milliseconds(100)};
  bool receive_own_messages = false;
};

class SocketCanBus final : public CanBus {
 public:
  // Fails with EAFNOSUPPORT on a kernel without CAN, ENODEV for an unknown interface.
  static Result<std::unique_ptr<SocketCanBus>> Open(const SocketCanOptions& options);

  int send(const can_frame& frame) override;
  int receive(CanFrameEvent* out) override;
  int wait(Duration timeout) override;
  int fd() const override { return fd_.get(); }
  uint64_t fd_generation() const override { return generation_; }
  CanBusStats stats() const override { return stats_; }
  const std::string& interface() const { return options_.interface; }

 private:
  explicit SocketCanBus(const SocketCanOptions& options) : options_(options) {}
  // Creates, configures and binds a socket; -errno on failure.
  static Result<UniqueFd> MakeSocket(const SocketCanOptions& options);
  // Called on errors that mean the interface went away or down.
  void mark_broken(int err);
  // Re-creates the socket if it is broken, the interface is up and the interval has passed.
  void maybe_reopen();

  SocketCanOptions options_;
  UniqueFd fd_;
  uint64_t generation_ = 0;
  bool broken_ = false;
  Timestamp last_reopen_attempt_{0};
  CanBusStats stats_;
};

}  // namespace omninav::can
