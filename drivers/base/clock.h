// Clock: the only source of time for the control loop, drivers and simulation.
//
// MonotonicClock is CLOCK_MONOTONIC with clock_nanosleep(TIMER_ABSTIME), so periodic loops use
// absolute deadlines and do not drift. SimClock is advanced explicitly by the simulation's stepper:
// sleep_until() blocks until the simulated time reaches the deadline (or the clock is shut down),
// which lets a simulated hour run in minutes and makes a run reproducible.
//
// Thread-safety: every method may be called from any thread.
#pragma once

#include <atomic>
#include <condition_variable>
#include <mutex>

#include "drivers/base/time.h"

namespace omninav {

class Clock {
 public:
  virtual ~Clock() = default;
  virtual Timestamp now() const = 0;
  // Returns false if the clock was shut down before the deadline (simulation ending).
  virtual bool sleep_until(Timestamp deadline) = 0;
};

class MonotonicClock final : public Clock {
 public:
  Timestamp now() const override;
  bool sleep_until(Timestamp deadline) override;
};

class SimClock final : public Clock {
 public:
  explicit SimClock(Timestamp start = Timestamp{0}) : now_ns_(start.count()) {}
  Timestamp now() const override { return Timestamp{now_ns_.load(std::memory_order_acquire)}; }
  bool sleep_until(Timestamp deadline) override;

  // Called by the simulation stepper. Time never goes backwards: earlier values are ignored.
  void advance_to(Timestamp t);
  void advance(Duration d) { advance_to(now() + d); }
  // Wakes every sleeper with false; later sleeps return false at once.
  void shutdown();
  bool is_shut_down() const { return shut_down_.load(std::memory_order_acquire); }

 private:
  std::atomic<int64_t> now_ns_;
  std::atomic<bool> shut_down_{false};
  // The mutex guards only the sleepers' wake-up; now() is lock-free. The control thread in the
  // simulation is the stepper and never sleeps on this clock.
  std::mutex mu_;
  std::condition_variable cv_;
};

}  // namespace omninav
