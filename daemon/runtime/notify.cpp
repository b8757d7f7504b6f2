#include "daemon/runtime/notify.h"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace omninav {

Result<SystemdNotifier> SystemdNotifier::FromEnvironment() {
  SystemdNotifier n;
  const char* sock = std::getenv("NOTIFY_SOCKET");
  if (sock && *sock) {
    std::string addr(sock);
    if (addr[0] == '@') addr[0] = '\0';  // abstract namespace
    if (addr[0] != '/' && addr[0] != '\0')
      return Status::Invalid("NOTIFY_SOCKET must be an absolute path or an @abstract name");
    if (addr.size() >= sizeof(sockaddr_un::sun_path))
      return Status::Invalid("NOTIFY_SOCKET is too long");
    n.address_ = addr;
    n.fd_.reset(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
    if (!n.fd_) return Status::FromErrno(errno, "socket(AF_UNIX, SOCK_DGRAM)");
  }
  if (const char* us = std::getenv("WATCHDOG_USEC"); us && *us) {
    char* end = nullptr;
    const unsigned long long v = std::strtoull(us, &end, 10);
    bool ours = true;
    if (const char* pid = std::getenv("WATCHDOG_PID"); pid && *pid)
      ours = std::strtol(pid, nullptr, 10) == ::getpid();
    if (end && *end == '\0' && v > 0 && ours) n.watchdog_ = std::chrono::microseconds(v);
  }
  return n;
}

Status SystemdNotifier::Notify(std::string_view message) {
  if (!fd_) return Status::Ok();
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, address_.data(), address_.size());
  const socklen_t len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + address_.size() +
                                               (address_[0] == '\0' ? 0 : 1));
  const ssize_t n = ::sendto(fd_.get(), message.data(), message.size(), MSG_NOSIGNAL,
                             reinterpret_cast<const sockaddr*>(&addr), len);
  if (n < 0) return Status::FromErrno(errno, "sd_notify sendto");
  return Status::Ok();
}

Status SystemdNotifier::SetStatus(std::string_view text) {
  std::string m = "STATUS=";
  for (char ch : text) m.push_back(ch == '\n' ? ' ' : ch);  // one line: systemd takes up to '\n'
  return Notify(m);
}

}  // namespace omninav
