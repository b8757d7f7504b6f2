#include "daemon/cli/client.h"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "drivers/base/clock.h"

namespace omninav {

Result<Client> Client::Connect(const std::string& socket_path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (socket_path.empty() || socket_path.size() >= sizeof(addr.sun_path))
    return Status::Invalid("bad socket path '" + socket_path + "'");
  std::memcpy(addr.sun_path, socket_path.c_str(), socket_path.size() + 1);
  UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (!fd) return Status::FromErrno(errno, "socket");
  if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) < 0)
    return Status::FromErrno(errno, "connect " + socket_path);
  return Client(std::move(fd));
}

Status Client::SendRaw(std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::send(fd_.get(), bytes.data(), bytes.size(), MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      return Status::FromErrno(errno, "send to omninavd");
    }
    bytes.remove_prefix(static_cast<size_t>(n));
  }
  return Status::Ok();
}

Result<std::string> Client::ReadLine(Duration timeout) {
  MonotonicClock clock;
  const Timestamp deadline = clock.now() + timeout;
  for (;;) {
    const auto nl = buffer_.find('\n');
    if (nl != std::string::npos) {
      std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      return line;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - clock.now());
    if (left.count() <= 0) return Status(ETIMEDOUT, "no reply from omninavd in time");
    pollfd p{fd_.get(), POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left.count()));
    if (r < 0) {
      if (errno == EINTR) continue;
      return Status::FromErrno(errno, "poll");
    }
    if (r == 0) continue;
    char buf[65536];
    const ssize_t n = ::recv(fd_.get(), buf, sizeof(buf), 0);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      return Status::FromErrno(errno, "recv from omninavd");
    }
    if (n == 0) return Status(EPIPE, "omninavd closed the connection");
    buffer_.append(buf, static_cast<size_t>(n));
  }
}

Result<nlohmann::json> Client::Call(const std::string& cmd, nlohmann::json fields,
                                    Duration timeout) {
  nlohmann::json j = fields.is_object() ? std::move(fields) : nlohmann::json::object();
  const int64_t id = next_id_++;
  j["id"] = id;
  j["cmd"] = cmd;
  if (Status s = SendRaw(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
      !s.ok())
    return s;
  for (;;) {
    auto line = ReadLine(timeout);
    if (!line) return line.take_status();
    auto reply = nlohmann::json::parse(*line, nullptr, false);
    if (reply.is_discarded() || !reply.is_object())
      return Status(EPROTO, "omninavd sent a line that is not a JSON object");
    const auto it = reply.find("id");
    if (it != reply.end() && *it == id) return reply;
    // An unsolicited error line (shutting down, permission denied) ends the conversation.
    if (reply.value("ok", true) == false) return reply;
  }
}

std::string DefaultClientSocketPath() {
  if (const char* s = std::getenv("OMNINAV_SOCKET"); s && *s) return s;
  return "/run/omninav/omninavd.sock";
}

}  // namespace omninav
