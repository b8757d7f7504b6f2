// FaultyCanBus: wraps one CanBus endpoint and injects what a real bus and a real host stack do
// that vcan and the in-process bus never do: lost, late and duplicated frames, CAN error events
// (bus-off, error passive, restarted) and TX back-pressure (ENOBUFS). The faults are drawn from a
// seeded generator, so a run with the same seed and the same call sequence is identical.
//
// Delayed frames are handed out by later receive() calls once the clock has reached their release
// time (they may overtake newer frames, as frames stuck in a busy host stack do); delayed sends
// are flushed by later send()/receive() calls.
//
// Thread-safety: like the wrapped endpoint, one thread.
#pragma once

#include <deque>
#include <random>

#include "drivers/base/clock.h"
#include "drivers/can/can_bus.h"

namespace omninav::can {

struct CanFaultOptions {
  double tx_drop_probability = 0.0;
  double rx_drop_probability = 0.0;
  double tx_duplicate_probability = 0.0;
  double rx_duplicate_probability = 0.0;
  double tx_delay_probability = 0.0;
  double rx_delay_probability = 0.0;
  Duration delay{std::chrono::milliseconds(15)};
  // Only data frames with (id & match_mask) == (match_id & match_mask) are affected (default: all).
  uint32_t match_id = 0;
  uint32_t match_mask = 0;
  uint64_t seed = 1;
};

struct CanFaultStats {
  uint64_t tx_dropped = 0;
  uint64_t rx_dropped = 0;
  uint64_t tx_duplicated = 0;
  uint64_t rx_duplicated = 0;
  uint64_t tx_delayed = 0;
  uint64_t rx_delayed = 0;
  uint64_t enobufs_injected = 0;
  uint64_t errors_injected = 0;
};

class FaultyCanBus final : public CanBus {
 public:
  FaultyCanBus(CanBus& inner, const Clock& clock, CanFaultOptions options = {});

  void set_options(const CanFaultOptions& options);
  // The next `sends` calls to send() fail with -ENOBUFS (a full TX queue) without sending.
  void inject_enobufs(int sends) { enobufs_pending_ += sends; }
  // An error event this endpoint's receive() returns next (its own controller's view).
  void inject_error(const can_frame& error_frame);
  // While down, send() fails with -ENETDOWN and received frames are lost (interface down).
  void set_down(bool down) { down_ = down; }

  int send(const can_frame& frame) override;
  int receive(CanFrameEvent* out) override;
  int wait(Duration timeout) override;
  int fd() const override { return inner_.fd(); }
  uint64_t fd_generation() const override { return inner_.fd_generation(); }
  CanBusStats stats() const override;
  const CanFaultStats& fault_stats() const { return faults_; }

 private:
  struct Held {
    CanFrameEvent ev;
    Timestamp release;
  };
  bool affected(const can_frame& f) const;
  bool chance(double p);
  void flush_tx();

  CanBus& inner_;
  const Clock& clock_;
  CanFaultOptions options_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  int enobufs_pending_ = 0;
  bool down_ = false;
  std::deque<CanFrameEvent> injected_;
  std::deque<Held> held_rx_;
  std::deque<Held> held_tx_;
  std::deque<CanFrameEvent> duplicate_rx_;
  CanFaultStats faults_;
  uint64_t tx_failed_ = 0;
};

}  // namespace omninav::can
