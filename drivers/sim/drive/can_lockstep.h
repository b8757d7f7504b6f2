// CanLockstep: runs CAN peers (the master, simulated drives, a recorder) on an in-process bus in
// lockstep with a SimClock. Each tick advances the clock, calls every peer's step(now) in the order
// they were added, then lets them take their frames until nobody has anything left — so every
// frame sent in a tick is handled in that tick, in a fixed order, and the run is reproducible.
//
// Thread-safety: one thread (the simulation stepper).
#pragma once

#include <functional>
#include <vector>

#include "drivers/base/clock.h"

namespace omninav::sim {

class CanLockstep {
 public:
  CanLockstep(SimClock& clock, Duration tick) : clock_(clock), tick_(tick) {}

  // `process` drains the peer's bus and returns how many events it took.
  void add(std::function<void(Timestamp)> step, std::function<int()> process);
  template <typename Peer>
  void add(Peer& peer) {
    add([&peer](Timestamp now) { peer.step(now); }, [&peer] { return peer.process_bus(); });
  }

  // One tick. Returns false if the frames never settled (a peer ping-pong: a bug).
  bool tick();
  // Ticks until the clock reaches `t`; `each` (if set) runs after every tick.
  bool run_until(Timestamp t, const std::function<void(Timestamp)>& each = {});
  bool run_for(Duration d, const std::function<void(Timestamp)>& each = {}) {
    return run_until(clock_.now() + d, each);
  }
  Timestamp now() const { return clock_.now(); }

 private:
  struct Peer {
    std::function<void(Timestamp)> step;
    std::function<int()> process;
  };
  SimClock& clock_;
  Duration tick_;
  std::vector<Peer> peers_;
};

}  // namespace omninav::sim
