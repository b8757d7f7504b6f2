// Where omninavd's command socket comes from, and who may use it.
//
// Socket activation first (systemd passes an AF_UNIX SOCK_STREAM listener, omninavd.socket), else
// bind a path: --socket, the config's [daemon] socket, $RUNTIME_DIRECTORY/omninavd.sock, or
// /run/omninav/omninavd.sock. A bound socket gets mode 0660 (configurable) so that the daemon's
// group can talk to it; a stale socket file left by a crash is replaced only if nobody answers on
// it (a second daemon on the same path is refused).
//
// PeerPolicy decides from SO_PEERCRED (and SO_PEERGROUPS for supplementary groups) whether a
// connected peer may send commands: root, the daemon's own uid, the daemon's own gid, and the
// configured allowed uids/gids.
//
// Thread-safety: functions are start-up helpers (main thread); PeerPolicy is an immutable value
// used by the server thread.
#pragma once

#include <sys/types.h>
#include <unistd.h>

#include <cstdint>
#include <string>
#include <vector>

#include "drivers/base/status.h"
#include "drivers/base/unique_fd.h"

namespace omninav {

struct ListenSocket {
  UniqueFd fd;
  std::string path;        // the bound path ("" when it came from systemd)
  bool activated = false;  // passed by systemd (do not unlink on exit)
};

// The listener systemd passed (sd_listen_fds), or an invalid fd when none was passed. An fd that
// is not a listening AF_UNIX stream socket is an error.
Result<ListenSocket> ListenSocketFromSystemd();

// Binds and listens on `path` (non-blocking, close-on-exec) and chmods it to `mode`.
Result<ListenSocket> BindListenSocket(const std::string& path, uint32_t mode);

// --socket / config / $RUNTIME_DIRECTORY / /run/omninav, in that order.
std::string DefaultSocketPath(const std::string& flag, const std::string& config);

struct PeerCredentials {
  pid_t pid = 0;
  uid_t uid = 0;
  gid_t gid = 0;
  std::vector<gid_t> groups;  // supplementary (SO_PEERGROUPS), may be empty
};
Result<PeerCredentials> GetPeerCredentials(int fd);

class PeerPolicy {
 public:
  PeerPolicy() : PeerPolicy(::geteuid(), ::getegid(), {}, {}) {}
  // `allow_root` is false only in tests that need a refused peer while running as root.
  PeerPolicy(uid_t self_uid, gid_t self_gid, std::vector<uint32_t> allowed_uids,
             std::vector<uint32_t> allowed_gids, bool allow_root = true)
      : self_uid_(self_uid),
        self_gid_(self_gid),
        uids_(std::move(allowed_uids)),
        gids_(std::move(allowed_gids)),
        allow_root_(allow_root) {}
  bool Allows(const PeerCredentials& peer) const;

 private:
  uid_t self_uid_;
  gid_t self_gid_;
  std::vector<uint32_t> uids_;
  std::vector<uint32_t> gids_;
  bool allow_root_;
};

}  // namespace omninav
