#include "daemon/runtime/realtime_sim_drives.h"

#include <algorithm>

#include "drivers/sim/drive/sim_drive.h"

namespace omninav {

RealtimeSimDrives::RealtimeSimDrives(can::InProcessCanNetwork& net, const Clock& clock)
    : clock_(clock), left_bus_(net.connect("left")), right_bus_(net.connect("right")) {
  thread_ = std::thread([this] { Run(); });
}

RealtimeSimDrives::~RealtimeSimDrives() {
  stop_.store(true);
  thread_.join();
}

void RealtimeSimDrives::Run() {
  using std::chrono::milliseconds;
  sim::SimDriveOptions lo, ro;
  lo.node_id = 1;
  ro.node_id = 2;
  sim::SimDrive left(*left_bus_, lo, clock_.now()), right(*right_bus_, ro, clock_.now());
  while (!stop_.load()) {
    const Timestamp now = clock_.now();
    const Timestamp due =
        std::min(left.next_deadline(milliseconds(2)), right.next_deadline(milliseconds(2)));
    // Either endpoint's frames wake us: the master's broadcasts (SYNC, NMT) reach both, and the
    // RPDOs come right after the SYNC.
    if (due > now) left_bus_->wait(due - now);
    left.process_bus();  // frames first: a SYNC samples the plant at its own timestamp
    right.process_bus();
    left.step(clock_.now());
    right.step(clock_.now());
    SimDriveTruth t{};
    t.left_counts_per_s = left.plant().velocity();
    t.right_counts_per_s = right.plant().velocity();
    t.left_power = left.power();
    t.right_power = right.power();
    truth_.write(t);
  }
}

}  // namespace omninav
