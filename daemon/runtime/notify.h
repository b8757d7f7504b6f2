// SystemdNotifier: the sd_notify protocol (READY=1, STATUS=..., STOPPING=1, WATCHDOG=1) spoken
// directly on $NOTIFY_SOCKET, a datagram socket (path or '@' abstract name) given by systemd.
//
// Done in-tree rather than through libsystemd so that tests can capture every message on a socket
// of their own and the daemon controls exactly when WATCHDOG=1 goes out: the main thread sends it
// only when the control loop's cycle counter has advanced since the last ping.
//
// Thread-safety: main thread only (one datagram per call; no state but the fd).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "drivers/base/status.h"
#include "drivers/base/time.h"
#include "drivers/base/unique_fd.h"

namespace omninav {

class SystemdNotifier {
 public:
  // From the environment: NOTIFY_SOCKET, WATCHDOG_USEC (and WATCHDOG_PID, which must be ours).
  // Without NOTIFY_SOCKET every call is a successful no-op.
  static Result<SystemdNotifier> FromEnvironment();

  bool enabled() const { return fd_.valid(); }
  // The watchdog interval systemd expects pings within (0 = no watchdog).
  Duration watchdog_interval() const { return watchdog_; }

  Status Notify(std::string_view message);
  Status Ready() { return Notify("READY=1"); }
  Status Stopping() { return Notify("STOPPING=1"); }
  Status Watchdog() { return Notify("WATCHDOG=1"); }
  Status SetStatus(std::string_view text);

 private:
  UniqueFd fd_;
  std::string address_;  // sun_path bytes ('\0'-prefixed for abstract names)
  Duration watchdog_{0};
};

}  // namespace omninav
