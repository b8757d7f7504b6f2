// Perception: the mailboxes and queues between omninavd's control thread and its vision, stereo
// and storage threads (architecture.md: Latest<T> for the newest value, SPSC queues for requests
// and answers). The control thread only ever reads a Latest, try_enqueues into a pre-allocated
// queue or writes an eventfd: no lock, no allocation on its cycle.
//
//   vision  --VisualInput, LocalizationInput, VisionStatus--> control     (Latest)
//   stereo  --ObstacleSnapshot-->                             control     (Latest)
//   control --ControlView (target node, odometry, pan)-->     vision, stereo (Latest)
//   control --Effect kStoreNode / kLocalize-->                vision      (SPSC to_vision)
//   control --Effect kPlanRoute-->                            storage     (SPSC to_storage + wake)
//   vision  --StoreJob / ScoreJob-->                          storage     (SPSC jobs + wake)
//   storage --Command kNodeStored / kRoute-->                 control     (SPSC answers)
//
// Simulation lockstep: `inflight` counts requests a worker has started but not yet answered and
// that need no further camera frame (plans, stores, scores). The control thread waits for it to be
// zero before each step, so answers land on the same cycle whatever the machine load.
//
// Thread-safety: as annotated on each member.
#pragma once

#include <sys/eventfd.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>

#include "daemon/runtime/spsc_queue.h"
#include "daemon/services/node_storage.h"
#include "daemon/services/observation.h"
#include "drivers/base/latest.h"
#include "drivers/base/unique_fd.h"
#include "nav/obstacle/obstacle_snapshot.h"
#include "nav/statemachine/effects.h"
#include "nav/statemachine/inputs.h"

namespace omninav {

// What the control thread tells the sensor threads each cycle.
struct ControlView {
  Timestamp stamp{0};
  uint64_t cycle = 0;
  uint32_t vision_target_node = sm::kNoNode;  // State::vision_target_node
  bool mapping = false;
  sm::Pose2 odom;      // odometry pose (the obstacle grid's frame)
  double pan_rad = 0;  // stereo head pan target
  bool odom_valid = false;
};

// What the vision thread reports for status (matches, the newest node's waypoint score).
struct VisionStatus {
  Timestamp stamp{0};
  uint64_t frames = 0;
  int matches = -1;  // positive matches with the target node (-1: none computed)
  uint32_t scored_node = sm::kNoNode;
  double score = -1;  // Eq. 3 entropy of scored_node (nats)
  double score_threshold = 0;
  bool score_ok = false;
  int score_matches = 0;
};

// Vision -> storage work (allocated on the vision thread, never on the control thread).
struct StorageJob {
  enum class Kind { kStore, kScore } kind = Kind::kStore;
  sm::Effect effect;                  // kStore: the state machine's request
  services::NodeCapture capture;      // kStore: the view at the node
  uint32_t node = sm::kNoNode;        // kScore
  services::Observation observation;  // kScore: the node matched from its validation view
};

// An eventfd a producer writes to wake a worker blocked in poll().
class Wakeup {
 public:
  Wakeup() : fd_(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)) {}
  int fd() const { return fd_.get(); }
  void Notify() const {
    const uint64_t one = 1;
    ssize_t r = ::write(fd_.get(), &one, sizeof(one));
    (void)r;
  }
  void Drain() const {
    uint64_t v;
    ssize_t r = ::read(fd_.get(), &v, sizeof(v));
    (void)r;
  }

 private:
  UniqueFd fd_;
};

using EffectQueue = moodycamel::ReaderWriterQueue<sm::Effect>;
using AnswerQueue = moodycamel::ReaderWriterQueue<sm::Command>;
using StorageJobQueue = moodycamel::ReaderWriterQueue<StorageJob>;

struct Perception {
  static constexpr size_t kCapacity = 64;
  Latest<sm::VisualInput> visual;                // vision writes
  Latest<sm::LocalizationInput> localization;    // vision writes
  Latest<VisionStatus> vision_status;            // vision writes
  Latest<obstacle::ObstacleSnapshot> obstacles;  // stereo writes
  Latest<ControlView> view;                      // control writes
  EffectQueue to_vision{kCapacity};              // control -> vision
  EffectQueue to_storage{kCapacity};             // control -> storage
  StorageJobQueue storage_jobs{kCapacity};       // vision -> storage
  AnswerQueue answers{kCapacity};                // storage -> control
  Wakeup storage_wake;
  std::atomic<int> inflight{0};
  // Vision has work beyond the target node (a node waiting for its validation view): in
  // simulation, frames are rendered only while someone needs them.
  std::atomic<bool> vision_busy{false};

  void Started() { inflight.fetch_add(1, std::memory_order_acq_rel); }
  void Finished() {
    inflight.fetch_sub(1, std::memory_order_acq_rel);
    inflight.notify_all();
  }
  // Simulation lockstep (control thread): blocks while a started request is unanswered.
  void WaitIdle() const {
    for (int n = inflight.load(std::memory_order_acquire); n != 0;
         n = inflight.load(std::memory_order_acquire))
      inflight.wait(n, std::memory_order_acquire);
  }
};

}  // namespace omninav
