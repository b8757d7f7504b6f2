#include "drivers/sim/drive/can_lockstep.h"

namespace omninav::sim {

void CanLockstep::add(std::function<void(Timestamp)> step, std::function<int()> process) {
  peers_.push_back({std::move(step), std::move(process)});
}

bool CanLockstep::tick() {
  clock_.advance(tick_);
  const Timestamp now = clock_.now();
  for (Peer& p : peers_)
    if (p.step) p.step(now);
  for (int round = 0; round < 1000; ++round) {
    int n = 0;
    for (Peer& p : peers_)
      if (p.process) n += p.process();
    if (n == 0) return true;
  }
  return false;
}

bool CanLockstep::run_until(Timestamp t, const std::function<void(Timestamp)>& each) {
  while (clock_.now() < t) {
    if (!tick()) return false;
    if (each) each(clock_.now());
  }
  return true;
}

}  // namespace omninav::sim
