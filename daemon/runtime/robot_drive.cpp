#include "daemon/runtime/robot_drive.h"

#include <pthread.h>
#include <sched.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "daemon/runtime/drive_inputs.h"
#include "daemon/runtime/sim_robot.h"
#include "drivers/can/socketcan_bus.h"

namespace omninav {
namespace {
constexpr const char* kLog = "can";
// The loop wakes at least this often even if the master has nothing due (it always has: SYNC).
constexpr Duration kMaxSleep = std::chrono::milliseconds(100);
enum : uint64_t { kTagBus = 1, kTagTimer = 2, kTagStop = 3 };

timespec ToTimespec(Timestamp t) {
  const int64_t ns = std::max<int64_t>(t.count(), 1);  // 0 would disarm the timer
  return timespec{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
}
}  // namespace

RobotDrive::RobotDrive(std::unique_ptr<can::CanBus> bus, const motor::DiffDriveOptions& options,
                       const Clock& clock, RobotDriveOptions drive_options)
    : bus_(std::move(bus)),
      master_(*bus_, options),
      geometry_(options.geometry),
      clock_(clock),
      options_(std::move(drive_options)) {}

Result<std::unique_ptr<RobotDrive>> RobotDrive::Open(const Config& config, const Clock& clock,
                                                     RobotDriveOptions options) {
  const motor::DiffDriveOptions mo =
      MasterOptionsFromConfig(config.can, config.daemon.control_rate_hz);
  if (Status s = mo.Validate(); !s.ok()) return Status::Invalid("[can]: " + s.message());
  can::SocketCanOptions so;
  so.interface = config.can.interface;
  so.filters = motor::DiffDriveMaster::Filters(mo);
  auto bus = can::SocketCanBus::Open(so);
  if (!bus)
    return Status(bus.status().code(),
                  "[can] interface \"" + config.can.interface + "\": " + bus.status().message());
  return Create(std::move(*bus), mo, clock, std::move(options));
}

Result<std::unique_ptr<RobotDrive>> RobotDrive::Create(
    std::unique_ptr<can::CanBus> bus, const motor::DiffDriveOptions& master_options,
    const Clock& clock, RobotDriveOptions options) {
  if (!bus) return Status::Invalid("RobotDrive: no bus");
  if (Status s = master_options.Validate(); !s.ok()) return s;
  std::unique_ptr<RobotDrive> d(
      new RobotDrive(std::move(bus), master_options, clock, std::move(options)));
  if (Status s = d->Start(); !s.ok()) return s;
  return d;
}

Status RobotDrive::Start() {
  epoll_fd_.reset(::epoll_create1(EPOLL_CLOEXEC));
  if (!epoll_fd_) return Status::FromErrno(errno, "epoll_create1");
  timer_fd_.reset(::timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC | TFD_NONBLOCK));
  if (!timer_fd_) return Status::FromErrno(errno, "timerfd_create");
  stop_fd_.reset(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  if (!stop_fd_) return Status::FromErrno(errno, "eventfd");
  for (auto [fd, tag] : {std::pair{timer_fd_.get(), uint64_t{kTagTimer}},
                         std::pair{stop_fd_.get(), uint64_t{kTagStop}}}) {
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.u64 = tag;
    if (::epoll_ctl(epoll_fd_.get(), EPOLL_CTL_ADD, fd, &ev) != 0)
      return Status::FromErrno(errno, "epoll_ctl");
  }
  if (Status s = master_.start(); !s.ok()) return s;
  Publish();
  thread_ = std::thread([this] { Run(); });
  return Status::Ok();
}

RobotDrive::~RobotDrive() {
  if (thread_.joinable()) Shutdown(clock_.now());
}

void RobotDrive::Publish() {
  state_.write(master_.state());
  odom_.write(master_.odometry());
}

void RobotDrive::Run() {
  pthread_setname_np(pthread_self(), "omni-can");
  if (options_.realtime) {
    sched_param sp{};
    sp.sched_priority = options_.realtime_priority;
    const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    if (err != 0)
      OMNI_WARN(kLog,
                "realtime: SCHED_FIFO priority %d refused for the CAN thread (%s); running "
                "degraded at normal priority",
                options_.realtime_priority, std::strerror(err));
    else
      OMNI_INFO(kLog, "realtime: CAN thread SCHED_FIFO priority %d", options_.realtime_priority);
    if (options_.on_realtime) options_.on_realtime(err == 0);
  }

  int bus_fd = -1;
  uint64_t bus_generation = ~uint64_t{0};
  bool shutting_down = false;
  Timestamp give_up{0};
  uint64_t last_command_version = 0;
  LogCounter epoll_errors;
  OMNI_INFO(kLog, "CAN thread: CiA 402 master running");

  for (;;) {
    // The bus socket may have been re-created (interface down and up): follow it.
    if (bus_->fd_generation() != bus_generation || bus_->fd() != bus_fd) {
      if (bus_fd >= 0) ::epoll_ctl(epoll_fd_.get(), EPOLL_CTL_DEL, bus_fd, nullptr);
      bus_fd = bus_->fd();
      bus_generation = bus_->fd_generation();
      if (bus_fd >= 0) {
        epoll_event ev{};
        ev.events = EPOLLIN;
        ev.data.u64 = kTagBus;
        if (::epoll_ctl(epoll_fd_.get(), EPOLL_CTL_ADD, bus_fd, &ev) != 0) bus_fd = -1;
      }
    }

    master_.process_bus();
    Timestamp now = clock_.now();
    if (command_.version() != last_command_version) {
      last_command_version = command_.version();
      if (auto c = command_.read()) {
        master_.set_wheel_velocities(c->left_radps, c->right_radps, c->stamp);
        if (c->have_pan) master_.set_pan_target(c->pan_rad, c->pan_stamp);
      }
    }
    if (!shutting_down && stop_requested_.load(std::memory_order_acquire)) {
      shutting_down = true;
      master_.shutdown(now);
      give_up = now + 2 * master_.options().shutdown_timeout;
      OMNI_INFO(kLog, "CAN thread: quick stop and disable");
    }
    master_.step(now);
    Publish();
    wakeups_.fetch_add(1, std::memory_order_relaxed);
    if (shutting_down && (master_.shut_down() || now >= give_up)) {
      if (!master_.shut_down())
        OMNI_WARN(kLog, "CAN thread: the drives did not confirm the shutdown in time");
      break;
    }

    // Sleep until the master's next deadline, a frame, or a stop request.
    const Timestamp due = std::min(master_.next_deadline(), now + kMaxSleep);
    itimerspec its{};
    its.it_value = ToTimespec(due);
    ::timerfd_settime(timer_fd_.get(), TFD_TIMER_ABSTIME, &its, nullptr);
    epoll_event events[4];
    const int n = ::epoll_wait(epoll_fd_.get(), events, 4, -1);
    if (n < 0 && errno != EINTR) {
      if (epoll_errors.first()) OMNI_ERR(kLog, "epoll_wait: %s", std::strerror(errno));
    }
    for (int i = 0; i < n; ++i) {
      uint64_t v;
      if (events[i].data.u64 == kTagTimer) {
        [[maybe_unused]] ssize_t r = ::read(timer_fd_.get(), &v, sizeof(v));
      } else if (events[i].data.u64 == kTagStop) {
        [[maybe_unused]] ssize_t r = ::read(stop_fd_.get(), &v, sizeof(v));
      }
    }
  }
  finished_.store(true, std::memory_order_release);
  OMNI_INFO(kLog, "CAN thread: stopped");
}

sm::OdometryInput RobotDrive::odometry() const {
  const auto o = odom_.read();
  return o ? ToOdometryInput(*o) : sm::OdometryInput{};
}

sm::MotorInput RobotDrive::motor() const {
  const auto s = state_.read();
  return s ? ToMotorInput(*s) : sm::MotorInput{};
}

void RobotDrive::Command(double v_mps, double w_radps, Timestamp now) {
  const WheelSpeeds w = TwistToWheels(geometry_, v_mps, w_radps);
  pending_.left_radps = w.left_radps;
  pending_.right_radps = w.right_radps;
  pending_.stamp = now;
  command_.write(pending_);
}

void RobotDrive::CommandPan(double pan_rad, Timestamp now) {
  // Sent with the next wheel command (the control loop commands both every cycle).
  pending_.have_pan = true;
  pending_.pan_rad = pan_rad;
  pending_.pan_stamp = now;
}

void RobotDrive::Shutdown(Timestamp now) {
  (void)now;
  stop_requested_.store(true, std::memory_order_release);
  const uint64_t one = 1;
  [[maybe_unused]] ssize_t r = ::write(stop_fd_.get(), &one, sizeof(one));
  if (thread_.joinable()) thread_.join();
}

}  // namespace omninav
