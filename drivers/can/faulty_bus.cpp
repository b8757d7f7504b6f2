#include "drivers/can/faulty_bus.h"

#include <cerrno>

namespace omninav::can {

FaultyCanBus::FaultyCanBus(CanBus& inner, const Clock& clock, CanFaultOptions options)
    : inner_(inner), clock_(clock), options_(options), rng_(options.seed) {}

void FaultyCanBus::set_options(const CanFaultOptions& options) {
  options_ = options;
  rng_.seed(options.seed);
}

void FaultyCanBus::inject_error(const can_frame& error_frame) {
  CanFrameEvent ev;
  ev.frame = error_frame;
  ev.frame.can_id |= CAN_ERR_FLAG;
  ev.timestamp = clock_.now();
  injected_.push_back(ev);
  ++faults_.errors_injected;
}

bool FaultyCanBus::affected(const can_frame& f) const {
  if (f.can_id & CAN_ERR_FLAG) return false;
  return (f.can_id & options_.match_mask) == (options_.match_id & options_.match_mask);
}

bool FaultyCanBus::chance(double p) {
  // Always draw, so the sequence of decisions does not depend on which probabilities are zero.
  const double u = uniform_(rng_);
  return u < p;
}

void FaultyCanBus::flush_tx() {
  const Timestamp now = clock_.now();
  while (!held_tx_.empty() && held_tx_.front().release <= now) {
    [[maybe_unused]] int rc = inner_.send(held_tx_.front().ev.frame);
    held_tx_.pop_front();
  }
}

int FaultyCanBus::send(const can_frame& frame) {
  flush_tx();
  if (down_) {
    ++tx_failed_;
    return -ENETDOWN;
  }
  if (enobufs_pending_ > 0) {
    --enobufs_pending_;
    ++faults_.enobufs_injected;
    ++tx_failed_;
    return -ENOBUFS;
  }
  if (affected(frame)) {
    const bool drop = chance(options_.tx_drop_probability);
    const bool delay = chance(options_.tx_delay_probability);
    const bool dup = chance(options_.tx_duplicate_probability);
    if (drop) {
      ++faults_.tx_dropped;
      return 0;  // lost on the wire: the sender cannot know
    }
    if (delay) {
      ++faults_.tx_delayed;
      held_tx_.push_back({CanFrameEvent{frame, clock_.now()}, clock_.now() + options_.delay});
      return 0;
    }
    if (dup) {
      ++faults_.tx_duplicated;
      const int rc = inner_.send(frame);
      if (rc < 0) return rc;
    }
  }
  return inner_.send(frame);
}

int FaultyCanBus::receive(CanFrameEvent* out) {
  flush_tx();
  if (!injected_.empty()) {
    *out = injected_.front();
    injected_.pop_front();
    return 1;
  }
  const Timestamp now = clock_.now();
  for (auto it = held_rx_.begin(); it != held_rx_.end(); ++it) {
    if (it->release <= now) {
      *out = it->ev;
      held_rx_.erase(it);
      return 1;
    }
  }
  if (!duplicate_rx_.empty()) {
    *out = duplicate_rx_.front();
    duplicate_rx_.pop_front();
    return 1;
  }
  while (true) {
    const int rc = inner_.receive(out);
    if (rc <= 0) return rc;
    if (down_) continue;
    if (!affected(out->frame)) return 1;
    const bool drop = chance(options_.rx_drop_probability);
    const bool delay = chance(options_.rx_delay_probability);
    const bool dup = chance(options_.rx_duplicate_probability);
    if (drop) {
      ++faults_.rx_dropped;
      continue;
    }
    if (delay) {
      ++faults_.rx_delayed;
      held_rx_.push_back({*out, now + options_.delay});
      continue;
    }
    if (dup) {
      ++faults_.rx_duplicated;
      duplicate_rx_.push_back(*out);
    }
    return 1;
  }
}

int FaultyCanBus::wait(Duration timeout) {
  if (!injected_.empty() || !duplicate_rx_.empty()) return 1;
  return inner_.wait(timeout);
}

CanBusStats FaultyCanBus::stats() const {
  CanBusStats s = inner_.stats();
  s.tx_failed += tx_failed_;
  return s;
}

}  // namespace omninav::can
