// Effects: what a step asks the rest of the daemon to do. A fixed-capacity list, so the step
// never allocates; the control thread hands each effect to its owner (storage thread for
// kStoreNode, vision thread for kLocalize, the planner for kPlanRoute, the log for everything).
// Answers come back as Commands (kNodeStored, kRoute) or as Inputs::localization.
//
// Thread-safety: plain values.
#pragma once

#include <array>
#include <cstdint>
#include <type_traits>

#include "drivers/base/time.h"
#include "nav/statemachine/inputs.h"
#include "nav/statemachine/modes.h"

namespace omninav::sm {

enum class EffectKind : uint8_t {
  kStoreNode,  // store a node at `pose` (map frame) with the current panorama; connect it to
               // `node` (kNoNode for the first node of a graph). Answer: Command kNodeStored.
  kLocalize,   // localize against the whole map. Answer: Inputs::localization with request_id.
  // Dijkstra from `node` to `other_node`. Answer: Command kRoute with request_id. `node`
  // kNoNode: from map pose `pose` (lost recovery): the route starts with a leg to a node the
  // planner picks near it.
  kPlanRoute,
  kLogEvent,  // something worth a log line / status event; nothing to do
};

enum class Event : uint8_t {
  kNone,
  kModeChanged,  // mode/phase: the new ones; reason: why
  kPhaseChanged,
  kCommandRejected,  // command_id, reason
  kNodeStored,       // node
  kNodeStoreFailed,
  kLocalized,           // node
  kLocalizationFailed,  // node, other_node: best two candidates
  kLegDone,             // node reached
  kGoalReached,         // node
  kHomingFailed,        // node that could not be reached
  kAlignmentTimeout,
  kHoldChanged,      // reason: new hold reason (kNone: moving again)
  kFaultResumed,     // node: the interrupted leg's target, resumed on odometry after a reset
  kConfirmByHoming,  // node, other_node: homing to the ambiguous best candidate to localize again
  kHomingDisagreesWithOdometry,  // node: homing settled off it by odometry; approach it again
  // node: a localization named it where trusted odometry puts the robot far from it; homing to
  // it, to localize again there (Params::localize_odometry_check_m)
  kLocalizationDisputed,
  // nothing recognised here: driving on odometry to a node near the pose guess to home there
  kLostRecovery,
  // node: a stop taken as reached on a weak view and odometry (Params::homing_weak_view_*)
  kWeakViewArrival,
  // node: a stop settled on the mean of many frames, one frame's noise staying above the
  // settling threshold (Params::homing_plateau_*)
  kHomingPlateau,
  kEffectsOverflow,
};

struct Effect {
  EffectKind kind = EffectKind::kLogEvent;
  Event event = Event::kNone;
  Reason reason = Reason::kNone;
  Mode mode = Mode::kReady;
  Phase phase = Phase::kNone;
  uint32_t request_id = 0;
  uint32_t command_id = 0;
  uint32_t node = kNoNode;
  uint32_t other_node = kNoNode;
  Pose2 pose;
  double travelled_m = 0;  // kStoreNode: odometry path length since the previous node
  Timestamp stamp{0};
  char name[64] = {};  // kStoreNode: the node's name from kAddNode ("": node-<id>)
};

inline constexpr int kMaxEffects = 8;

struct Effects {
  std::array<Effect, kMaxEffects> items{};
  uint8_t count = 0;
  bool overflowed = false;  // an effect was dropped (a bug: the capacity covers every path)

  bool push(const Effect& e) {
    if (count >= kMaxEffects) {
      overflowed = true;
      return false;
    }
    items[count++] = e;
    return true;
  }
  const Effect* begin() const { return items.data(); }
  const Effect* end() const { return items.data() + count; }
};

static_assert(std::is_trivially_copyable_v<Effects>);

}  // namespace omninav::sm
