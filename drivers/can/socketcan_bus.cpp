#include "drivers/can/socketcan_bus.h"

#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "drivers/base/log.h"

namespace omninav::can {
namespace {

constexpr const char* kLog = "can";

Timestamp Now(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return Timestamp{static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec};
}

// Whether the named interface exists and is administratively up; -errno if it does not exist.
int InterfaceUp(int any_fd, const std::string& name) {
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, name.c_str(), IFNAMSIZ - 1);
  if (::ioctl(any_fd, SIOCGIFFLAGS, &ifr) < 0) return -errno;
  return (ifr.ifr_flags & IFF_UP) ? 1 : 0;
}

bool MeansInterfaceGone(int err) {
  return err == ENETDOWN || err == ENODEV || err == ENXIO || err == EBADF;
}

}  // namespace

Result<UniqueFd> SocketCanBus::MakeSocket(const SocketCanOptions& o) {
  if (o.interface.empty() || o.interface.size() >= IFNAMSIZ)
    return Status::Invalid("CAN interface name '" + o.interface + "' is empty or too long");
  UniqueFd fd(::socket(AF_CAN, SOCK_RAW | SOCK_CLOEXEC | SOCK_NONBLOCK, CAN_RAW));
  if (!fd) {
    const int err = errno;
    if (err == EAFNOSUPPORT)
      return Status(err, "socket(AF_CAN): this kernel has no CAN support (EAFNOSUPPORT)");
    return Status::FromErrno(err, "socket(AF_CAN, SOCK_RAW, CAN_RAW)");
  }
  const unsigned int index = ::if_nametoindex(o.interface.c_str());
  if (index == 0) return Status::FromErrno(errno, "CAN interface " + o.interface);

  if (!o.filters.empty()) {
    if (::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_FILTER, o.filters.data(),
                     static_cast<socklen_t>(o.filters.size() * sizeof(can_filter))) < 0)
      return Status::FromErrno(errno, "setsockopt(CAN_RAW_FILTER)");
  }
  const can_err_mask_t err_mask = o.error_mask & CAN_ERR_MASK;
  if (::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) < 0)
    return Status::FromErrno(errno, "setsockopt(CAN_RAW_ERR_FILTER)");
  const int own = o.receive_own_messages ? 1 : 0;
  if (::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof(own)) < 0)
    return Status::FromErrno(errno, "setsockopt(CAN_RAW_RECV_OWN_MSGS)");
  const int on = 1;
  if (::setsockopt(fd.get(), SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on)) < 0)
    return Status::FromErrno(errno, "setsockopt(SO_TIMESTAMPNS)");

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) < 0)
    return Status::FromErrno(errno, "bind CAN_RAW to " + o.interface);
  return fd;
}

Result<std::unique_ptr<SocketCanBus>> SocketCanBus::Open(const SocketCanOptions& options) {
  auto fd = MakeSocket(options);
  if (!fd) return fd.take_status();
  std::unique_ptr<SocketCanBus> bus(new SocketCanBus(options));
  bus->fd_ = std::move(fd.value());
  return bus;
}

void SocketCanBus::mark_broken(int err) {
  if (!broken_)
    OMNI_WARN(kLog, "%s: %s; will re-open when it is back", options_.interface.c_str(),
              std::strerror(err));
  broken_ = true;
}

void SocketCanBus::maybe_reopen() {
  if (!broken_) return;
  const Timestamp now = Now(CLOCK_MONOTONIC);
  if (now - last_reopen_attempt_ < options_.reopen_interval) return;
  last_reopen_attempt_ = now;
  // The old socket still answers ioctls even when its interface is gone.
  const int up = fd_ ? InterfaceUp(fd_.get(), options_.interface) : 1;
  if (up <= 0) return;
  auto fd = MakeSocket(options_);
  if (!fd) return;
  fd_ = std::move(fd.value());
  ++generation_;
  ++stats_.reopens;
  broken_ = false;
  OMNI_NOTICE(kLog, "%s is back: socket re-opened", options_.interface.c_str());
}

int SocketCanBus::send(const can_frame& frame) {
  if (frame.len > CAN_MAX_DLEN) return -EINVAL;
  maybe_reopen();
  for (int attempt = 0;; ++attempt) {
    const ssize_t n = ::send(fd_.get(), &frame, sizeof(frame), MSG_DONTWAIT);
    if (n == static_cast<ssize_t>(sizeof(frame))) {
      ++stats_.tx_frames;
      return 0;
    }
    const int err = n < 0 ? errno : EIO;
    if (err == EINTR) continue;
    if ((err == ENOBUFS || err == EAGAIN) && attempt < options_.enobufs_retries) {
      ++stats_.tx_enobufs_retries;
      const timespec ts{0, static_cast<long>(options_.enobufs_retry_wait.count())};
      ::nanosleep(&ts, nullptr);
      continue;
    }
    ++stats_.tx_failed;
    if (MeansInterfaceGone(err)) mark_broken(err);
    return err == EAGAIN ? -ENOBUFS : -err;
  }
}

int SocketCanBus::receive(CanFrameEvent* out) {
  maybe_reopen();
  can_frame frame{};
  iovec iov{&frame, sizeof(frame)};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + 64];
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof(control);
  ssize_t n;
  do {
    n = ::recvmsg(fd_.get(), &msg, MSG_DONTWAIT);
  } while (n < 0 && errno == EINTR);
  if (n < 0) {
    const int err = errno;
    if (err == EAGAIN) return 0;
    if (MeansInterfaceGone(err)) mark_broken(err);
    return -err;
  }
  if (n != static_cast<ssize_t>(sizeof(frame))) return -EMSGSIZE;  // CAN FD frame: not ours

  Timestamp stamp = Now(CLOCK_MONOTONIC);
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
      const Timestamp real{static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec};
      const Timestamp offset = Now(CLOCK_REALTIME) - Now(CLOCK_MONOTONIC);
      stamp = real - offset;
    }
  }
  if (msg.msg_flags & MSG_TRUNC) return -EMSGSIZE;
  out->frame = frame;
  out->timestamp = stamp;
  if (out->is_error())
    ++stats_.rx_error_events;
  else
    ++stats_.rx_frames;
  return 1;
}

int SocketCanBus::wait(Duration timeout) {
  maybe_reopen();
  pollfd p{fd_.get(), POLLIN, 0};
  // ppoll: nanosecond timeouts, so a loop waking for a 10 ms SYNC is not rounded to whole ms.
  const int64_t ns = timeout.count() < 0 ? 0 : timeout.count();
  const timespec ts{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
  int rc;
  do {
    rc = ::ppoll(&p, 1, &ts, nullptr);
  } while (rc < 0 && errno == EINTR);
  if (rc < 0) return -errno;
  // POLLERR carries sk_err (ENETDOWN); receive() reports it.
  return rc;
}

}  // namespace omninav::can
