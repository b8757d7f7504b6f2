#include "drivers/base/clock.h"

#include <cerrno>
#include <ctime>

namespace omninav {

Timestamp MonotonicClock::now() const {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return Timestamp{static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec};
}

bool MonotonicClock::sleep_until(Timestamp deadline) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline.count() / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(deadline.count() % 1'000'000'000);
  int rc;
  do {
    rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  } while (rc == EINTR);
  return rc == 0;
}

bool SimClock::sleep_until(Timestamp deadline) {
  std::unique_lock lock(mu_);
  cv_.wait(lock, [&] { return is_shut_down() || now() >= deadline; });
  return !is_shut_down();
}

void SimClock::advance_to(Timestamp t) {
  {
    std::lock_guard lock(mu_);
    int64_t cur = now_ns_.load(std::memory_order_relaxed);
    if (t.count() <= cur) return;
    now_ns_.store(t.count(), std::memory_order_release);
  }
  cv_.notify_all();
}

void SimClock::shutdown() {
  {
    std::lock_guard lock(mu_);
    shut_down_.store(true, std::memory_order_release);
  }
  cv_.notify_all();
}

}  // namespace omninav
