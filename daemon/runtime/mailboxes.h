// The values that cross between omninavd's threads, and the queues that carry commands.
//
// Everything here is trivial (no default member initializers: Latest<T> memcpy's into a
// default-constructed T, which GCC's -Wclass-memaccess rejects for non-trivial types; create
// values with `T x{}`, which zeroes them) with fixed-size text, so it can live in a Latest<T>
// (seqlock mailbox) or a pre-allocated moodycamel queue: the control thread never allocates or
// locks to read or write them.
//
//   server thread  --ControlCommand--> control thread   (SPSC ReaderWriterQueue, bounded)
//   control thread --ControlReply-->   server thread    (SPSC ReaderWriterQueue + eventfd wake)
//   control thread --StateSnapshot-->  anyone           (Latest<StateSnapshot>)
#pragma once

#include <cstdint>
#include <cstring>
#include <string_view>

#include "daemon/server/protocol.h"
#include "drivers/base/time.h"

namespace omninav {

// Copies text into a fixed buffer, always NUL-terminated (truncates).
template <size_t N>
void CopyText(char (&dst)[N], std::string_view src) {
  const size_t n = src.size() < N - 1 ? src.size() : N - 1;
  std::memcpy(dst, src.data(), n);
  dst[n] = '\0';
}

struct ControlCommand {
  uint64_t token = 0;  // the server's handle for the reply
  protocol::Command command = protocol::Command::kStop;
  int64_t node_id = -1;  // resolved by the server (names are looked up before queuing)
  double node_x_m = 0, node_y_m = 0, node_theta_rad = 0;  // map_start --from: its stored pose
  char name[64] = {};                                     // node_add name
  double v_mps = 0, w_radps = 0, duration_s = 0;
};

struct ControlReply {
  uint64_t token = 0;
  bool ok = true;
  protocol::ErrorCode code = protocol::ErrorCode::kInternal;  // when !ok
  char message[160] = {};
  int64_t node_id = -1;   // node_add: the new node; goto: the target
  uint64_t goal_seq = 0;  // goto: the goal's sequence number (status.goal.seq)
};

// The robot and navigation state as the control thread last published it.
struct StateSnapshot {
  uint64_t cycle;     // control cycles done; advances only while the loop runs
  Timestamp stamp;    // clock time of the cycle (simulated time in simulation)
  char state[24];     // READY MAPPING LOCALIZING NAVIGATING STOPPED FAULT
  char substate[24];  // ALIGNMENT GENERAL_POSITIONING OBSTACLE_AVOIDANCE POSE_STABILIZATION
  double x_m, y_m, theta_rad;  // odometry pose (map frame once localized)
  bool pose_valid;
  double v_mps, w_radps;  // commanded
  int64_t current_node;   // last node reached / localized at
  int64_t goal_node;
  char goal_outcome[16];  // "" | active | reached | failed | cancelled
  uint64_t goal_seq;      // increments with every goto, so a waiting client sees its own
  int matches;            // positive matches with the target node (-1: none computed)
  double score;           // entropy waypoint score of the newest node (-1: none)
  int64_t scored_node;    // the node `score` belongs to
  bool score_ok;          // score above the threshold (a good waypoint)
  double progress;        // 0..1 along the current route
  int route_edges_left;
  char fault[96];
  // Simulation only: the plant's true pose and collisions (for checking, never for control).
  bool truth_valid;
  double truth_x_m, truth_y_m, truth_theta_rad;
  int collisions;
  // Timing of the control loop (for status and the benchmark).
  double last_period_ms;
  double max_overrun_ms;
  uint64_t overruns;
};

}  // namespace omninav
