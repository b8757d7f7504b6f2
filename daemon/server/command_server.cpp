#include "daemon/server/command_server.h"

#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <variant>

#include "drivers/base/log.h"

namespace omninav {
namespace {
constexpr uint64_t kListenTag = 0;
constexpr uint64_t kWakeTag = UINT64_MAX;
constexpr const char* kLog = "server";
}  // namespace

struct CommandServer::Client {
  ClientId id = 0;
  UniqueFd fd;
  PeerCredentials peer;
  std::string in;           // bytes not yet forming a full line
  bool discarding = false;  // inside an oversized line: drop bytes up to the next newline
  std::string out;          // reply bytes not yet written
  size_t out_offset = 0;
  uint32_t registered = EPOLLIN | EPOLLRDHUP;  // the epoll mask currently set
  bool peer_closed = false;                    // EOF seen: close once replies are flushed
};

Result<std::unique_ptr<CommandServer>> CommandServer::Create(UniqueFd listen_fd, Options options,
                                                             RequestHandler* handler) {
  UniqueFd ep(::epoll_create1(EPOLL_CLOEXEC));
  if (!ep) return Status::FromErrno(errno, "epoll_create1");
  UniqueFd wake(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
  if (!wake) return Status::FromErrno(errno, "eventfd");
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.u64 = kListenTag;
  if (::epoll_ctl(ep.get(), EPOLL_CTL_ADD, listen_fd.get(), &ev) < 0)
    return Status::FromErrno(errno, "epoll_ctl(listen)");
  ev.data.u64 = kWakeTag;
  if (::epoll_ctl(ep.get(), EPOLL_CTL_ADD, wake.get(), &ev) < 0)
    return Status::FromErrno(errno, "epoll_ctl(eventfd)");
  return std::unique_ptr<CommandServer>(new CommandServer(
      std::move(listen_fd), std::move(ep), std::move(wake), std::move(options), handler));
}

CommandServer::CommandServer(UniqueFd listen_fd, UniqueFd epoll_fd, UniqueFd wake_fd,
                             Options options, RequestHandler* handler)
    : listen_fd_(std::move(listen_fd)),
      epoll_fd_(std::move(epoll_fd)),
      wake_fd_(std::move(wake_fd)),
      options_(std::move(options)),
      handler_(handler) {}

CommandServer::~CommandServer() = default;

void CommandServer::Wake() {
  const uint64_t one = 1;
  // EAGAIN means the counter is already non-zero: a wake-up is pending anyway.
  ssize_t r = ::write(wake_fd_.get(), &one, sizeof(one));
  (void)r;
}

void CommandServer::Stop() {
  stopping_.store(true, std::memory_order_release);
  Wake();
}

Status CommandServer::Run() {
  epoll_event events[32];
  while (!stopping_.load(std::memory_order_acquire)) {
    const int n = ::epoll_wait(epoll_fd_.get(), events, 32, -1);
    if (n < 0) {
      if (errno == EINTR) continue;
      return Status::FromErrno(errno, "epoll_wait");
    }
    for (int i = 0; i < n; ++i) {
      const uint64_t tag = events[i].data.u64;
      if (tag == kListenTag) {
        Accept();
      } else if (tag == kWakeTag) {
        uint64_t v;
        ssize_t r = ::read(wake_fd_.get(), &v, sizeof(v));
        (void)r;
        if (handler_) handler_->OnWake(*this);
      } else {
        auto it = clients_.find(tag);
        if (it == clients_.end()) continue;  // closed earlier in this batch
        Client& c = *it->second;
        if (events[i].events & (EPOLLIN | EPOLLRDHUP | EPOLLHUP | EPOLLERR)) ReadFrom(c);
        // ReadFrom may have closed the client.
        it = clients_.find(tag);
        if (it != clients_.end() && (events[i].events & EPOLLOUT)) Flush(*it->second);
      }
    }
  }
  // Orderly shutdown: tell every client, then close.
  for (auto& [id, c] : clients_) {
    const std::string line =
        protocol::FormatError(nullptr, protocol::ErrorCode::kShuttingDown, "omninavd is stopping") +
        "\n";
    ssize_t r = ::send(c->fd.get(), line.data(), line.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    (void)r;
  }
  clients_.clear();
  return Status::Ok();
}

void CommandServer::Accept() {
  for (;;) {
    UniqueFd fd(::accept4(listen_fd_.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC));
    if (!fd) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return;
      if (errno == ECONNABORTED) continue;
      OMNI_WARN(kLog, "accept: %s", std::strerror(errno));
      return;  // EMFILE and friends: try again on the next readiness
    }
    auto peer = GetPeerCredentials(fd.get());
    auto refuse = [&](protocol::ErrorCode code, const std::string& why) {
      ++stats_.refused;
      const std::string line = protocol::FormatError(nullptr, code, why) + "\n";
      ssize_t r = ::send(fd.get(), line.data(), line.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      (void)r;
    };
    if (!peer) {
      refuse(protocol::ErrorCode::kInternal, peer.status().message());
      continue;
    }
    if (!options_.policy.Allows(*peer)) {
      OMNI_NOTICE(kLog, "refused peer pid %d uid %u gid %u (not in the allowed users/groups)",
                  static_cast<int>(peer->pid), peer->uid, peer->gid);
      refuse(protocol::ErrorCode::kPermissionDenied,
             "uid " + std::to_string(peer->uid) + " may not command omninavd");
      continue;
    }
    if (static_cast<int>(clients_.size()) >= options_.max_clients) {
      refuse(protocol::ErrorCode::kBusy, "too many clients");
      continue;
    }
    auto c = std::make_unique<Client>();
    c->id = next_id_++;
    c->peer = std::move(*peer);
    epoll_event ev{};
    ev.events = EPOLLIN | EPOLLRDHUP;
    ev.data.u64 = c->id;
    if (::epoll_ctl(epoll_fd_.get(), EPOLL_CTL_ADD, fd.get(), &ev) < 0) {
      OMNI_WARN(kLog, "epoll_ctl(client): %s", std::strerror(errno));
      continue;
    }
    c->fd = std::move(fd);
    OMNI_DEBUG(kLog, "client %llu connected (pid %d uid %u)",
               static_cast<unsigned long long>(c->id), static_cast<int>(c->peer.pid), c->peer.uid);
    ++stats_.accepted;
    clients_.emplace(c->id, std::move(c));
  }
}

void CommandServer::ReadFrom(Client& c) {
  const ClientId id = c.id;
  char buf[16384];
  for (;;) {
    const ssize_t n = ::recv(c.fd.get(), buf, sizeof(buf), 0);
    if (n == 0) {
      c.peer_closed = true;
      break;
    }
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      Close(id);
      return;
    }
    size_t start = 0;
    for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
      if (buf[i] != '\n') continue;
      if (c.discarding) {
        c.discarding = false;
      } else if (c.in.size() + (i - start) > options_.max_request_bytes) {
        c.in.clear();
        if (!RejectTooLarge(id)) return;
      } else {
        c.in.append(buf + start, i - start);
        std::string line = std::move(c.in);
        c.in.clear();
        HandleLine(c, line);
        if (!clients_.count(id)) return;
      }
      start = i + 1;
    }
    if (!c.discarding) {
      c.in.append(buf + start, static_cast<size_t>(n) - start);
      if (c.in.size() > options_.max_request_bytes) {
        c.in.clear();
        c.in.shrink_to_fit();
        c.discarding = true;
        if (!RejectTooLarge(id)) return;
      }
    }
  }
  if (c.peer_closed) {
    if (c.out.size() == c.out_offset) {
      Close(id);
    } else {
      UpdateInterest(c);  // stop polling for input; flush what is left
    }
  }
}

bool CommandServer::RejectTooLarge(ClientId id) {
  ++stats_.errors;
  return Send(id, protocol::FormatError(nullptr, protocol::ErrorCode::kTooLarge,
                                        "request longer than " +
                                            std::to_string(options_.max_request_bytes) +
                                            " bytes; discarded up to its newline"));
}

void CommandServer::HandleLine(Client& c, std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.find_first_not_of(" \t") == std::string_view::npos) return;  // blank line: ignore
  ++stats_.requests;
  auto parsed = protocol::ParseRequest(line);
  if (auto* err = std::get_if<protocol::Error>(&parsed)) {
    ++stats_.errors;
    Send(c.id, protocol::FormatError(*err));
    return;
  }
  if (stopping_.load(std::memory_order_acquire)) {
    Send(c.id, protocol::FormatError(std::get<protocol::Request>(parsed).id,
                                     protocol::ErrorCode::kShuttingDown, "omninavd is stopping"));
    return;
  }
  if (!handler_) {
    Send(c.id, protocol::FormatError(std::get<protocol::Request>(parsed).id,
                                     protocol::ErrorCode::kInternal, "no handler"));
    return;
  }
  handler_->OnRequest(*this, c.id, c.peer, std::move(std::get<protocol::Request>(parsed)));
}

bool CommandServer::Send(ClientId id, std::string_view line) {
  auto it = clients_.find(id);
  if (it == clients_.end()) return false;
  Client& c = *it->second;
  if (c.out.size() - c.out_offset + line.size() > options_.max_pending_reply_bytes) {
    ++stats_.dropped_slow;
    OMNI_NOTICE(kLog, "client %llu does not read its replies; closing it",
                static_cast<unsigned long long>(id));
    Close(id);
    return false;
  }
  c.out.append(line);
  c.out.push_back('\n');
  return Flush(c);
}

bool CommandServer::Flush(Client& c) {
  const ClientId id = c.id;
  while (c.out_offset < c.out.size()) {
    const ssize_t n = ::send(c.fd.get(), c.out.data() + c.out_offset, c.out.size() - c.out_offset,
                             MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      Close(id);  // EPIPE, ECONNRESET: the client went away
      return false;
    }
    c.out_offset += static_cast<size_t>(n);
  }
  if (c.out_offset == c.out.size()) {
    c.out.clear();
    c.out_offset = 0;
    if (c.peer_closed) {
      Close(id);
      return false;
    }
  } else if (c.out_offset > 65536) {
    c.out.erase(0, c.out_offset);
    c.out_offset = 0;
  }
  UpdateInterest(c);
  return true;
}

void CommandServer::UpdateInterest(Client& c) {
  const bool want_write = c.out_offset < c.out.size();
  const uint32_t mask = (c.peer_closed ? 0u : EPOLLIN | EPOLLRDHUP) | (want_write ? EPOLLOUT : 0u);
  if (mask == c.registered) return;
  epoll_event ev{};
  ev.events = mask;
  ev.data.u64 = c.id;
  if (::epoll_ctl(epoll_fd_.get(), EPOLL_CTL_MOD, c.fd.get(), &ev) == 0) c.registered = mask;
}

void CommandServer::Close(ClientId id) {
  auto it = clients_.find(id);
  if (it == clients_.end()) return;
  ::epoll_ctl(epoll_fd_.get(), EPOLL_CTL_DEL, it->second->fd.get(), nullptr);
  OMNI_DEBUG(kLog, "client %llu closed", static_cast<unsigned long long>(id));
  clients_.erase(it);
  if (handler_) handler_->OnDisconnect(id);
}

}  // namespace omninav
