#include "daemon/server/listen_socket.h"

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace omninav {
namespace {

Result<sockaddr_un> MakeAddress(const std::string& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(addr.sun_path))
    return Status::Invalid("socket path '" + path + "' is empty or longer than " +
                           std::to_string(sizeof(addr.sun_path) - 1) + " bytes");
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  return addr;
}

// True if something accepts connections on `path` (a live daemon).
bool SomeoneListens(const sockaddr_un& addr) {
  UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (!fd) return false;
  return ::connect(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) == 0;
}

}  // namespace

Result<ListenSocket> ListenSocketFromSystemd() {
  const int n = sd_listen_fds(/*unset_environment=*/1);
  if (n < 0) return Status::FromErrno(-n, "sd_listen_fds");
  if (n == 0) return ListenSocket{};
  if (n > 1)
    return Status::Invalid("systemd passed " + std::to_string(n) +
                           " sockets; omninavd.socket must have exactly one ListenStream=");
  const int fd = SD_LISTEN_FDS_START;
  const int r = sd_is_socket_unix(fd, SOCK_STREAM, /*listening=*/1, nullptr, 0);
  if (r < 0) return Status::FromErrno(-r, "checking the socket passed by systemd");
  if (r == 0)
    return Status::Invalid("the socket passed by systemd is not a listening AF_UNIX stream socket");
  ListenSocket s;
  s.fd.reset(fd);
  s.activated = true;
  // Our own loop is epoll-driven: make sure accept() never blocks, and the fd is not inherited.
  const int fl = ::fcntl(fd, F_GETFL);
  if (fl < 0 || ::fcntl(fd, F_SETFL, fl | O_NONBLOCK) < 0 || ::fcntl(fd, F_SETFD, FD_CLOEXEC) < 0)
    return Status::FromErrno(errno, "configuring the socket passed by systemd");
  return s;
}

Result<ListenSocket> BindListenSocket(const std::string& path, uint32_t mode) {
  auto addr = MakeAddress(path);
  if (!addr) return addr.take_status();
  UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!fd) return Status::FromErrno(errno, "socket(AF_UNIX)");
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode))
      return Status::Invalid(path + " exists and is not a socket; refusing to replace it");
    if (SomeoneListens(*addr))
      return Status(EADDRINUSE, "another omninavd is already listening on " + path);
    ::unlink(path.c_str());  // stale socket from a crashed daemon
  }
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&*addr), sizeof(sockaddr_un)) < 0)
    return Status::FromErrno(errno, "bind " + path);
  if (::chmod(path.c_str(), mode) < 0) {
    const int err = errno;
    ::unlink(path.c_str());
    return Status::FromErrno(err, "chmod " + path);
  }
  if (::listen(fd.get(), 64) < 0) {
    const int err = errno;
    ::unlink(path.c_str());
    return Status::FromErrno(err, "listen " + path);
  }
  ListenSocket s;
  s.fd = std::move(fd);
  s.path = path;
  return s;
}

std::string DefaultSocketPath(const std::string& flag, const std::string& config) {
  if (!flag.empty()) return flag;
  if (!config.empty()) return config;
  if (const char* rd = std::getenv("RUNTIME_DIRECTORY"); rd && *rd) {
    // RUNTIME_DIRECTORY may list several folders separated by ':'; the first is ours.
    std::string dir(rd);
    dir = dir.substr(0, dir.find(':'));
    return dir + "/omninavd.sock";
  }
  return "/run/omninav/omninavd.sock";
}

Result<PeerCredentials> GetPeerCredentials(int fd) {
  ucred cred{};
  socklen_t len = sizeof(cred);
  if (::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) < 0)
    return Status::FromErrno(errno, "SO_PEERCRED");
  PeerCredentials p;
  p.pid = cred.pid;
  p.uid = cred.uid;
  p.gid = cred.gid;
  gid_t groups[64];
  socklen_t glen = sizeof(groups);
  if (::getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, groups, &glen) == 0)
    p.groups.assign(groups, groups + glen / sizeof(gid_t));
  // ERANGE (more than 64 groups) or an old kernel: the primary gid still decides.
  return p;
}

bool PeerPolicy::Allows(const PeerCredentials& peer) const {
  if ((allow_root_ && peer.uid == 0) || peer.uid == self_uid_) return true;
  if (std::find(uids_.begin(), uids_.end(), peer.uid) != uids_.end()) return true;
  auto gid_ok = [&](gid_t g) {
    return g == self_gid_ || std::find(gids_.begin(), gids_.end(), g) != gids_.end();
  };
  if (gid_ok(peer.gid)) return true;
  return std::any_of(peer.groups.begin(), peer.groups.end(), gid_ok);
}

}  // namespace omninav
