// Inputs: the snapshot of the world the state machine's step consumes. Every part is trivially
// copyable so the daemon can carry it through Latest<T> mailboxes; the step never looks at
// another module's internals, only at these summaries.
//
// Frames: "odometry" is the motor driver's dead-reckoning frame; "map" is the frame the node
// poses are stored in (the mapping run's odometry). The state machine keeps the map-from-odometry
// correction itself and resets it whenever homing or localization pins the robot to a node.
//
// Thread-safety: plain values. The daemon's control thread fills one Inputs per cycle from the
// mailboxes (odometry from the CAN thread, visual observation from the vision thread, obstacle
// snapshot from the obstacle thread, localization result from the vision thread) and pops at
// most one Command from its command queue.
#pragma once

#include <array>
#include <cstdint>
#include <type_traits>

#include "drivers/base/time.h"
#include "nav/obstacle/obstacle_snapshot.h"
#include "nav/obstacle/pose2.h"
#include "nav/statemachine/modes.h"

namespace omninav::sm {

using obstacle::Pose2;

struct OdometryInput {
  bool valid = false;
  Pose2 pose;  // odometry frame
  double v_mps = 0;
  double w_radps = 0;
  Timestamp stamp{0};
};

// What the vision thread saw in its newest panorama, matched against `node` (the node the state
// machine asked it to match, State::vision_target_node).
struct VisualInput {
  bool valid = false;
  uint32_t node = kNoNode;
  int32_t positive_matches = 0;  // matches surviving the ratio test and RANSAC
  float match_ratio = 0;         // positive matches / features of the node, in [0, 1]
  // Homing vector in the robot frame (x = nose, y = left): the direction to move to reduce the
  // image error (already the motion command's direction, homing.md Eq. 1/2 sign convention).
  float home_vx = 0;
  float home_vy = 0;
  // Current heading minus the node's stored heading (rad), from the panoramas' relative
  // rotation; rotation_valid false when the vision thread could not estimate it.
  float rotation_rad = 0;
  bool rotation_valid = false;
  float homing_error = 0;  // image error (dimensionless); 0 at the node
  // Positive matches the node's own place gave when it was scored at teaching (the waypoint
  // score's view, taken a little way from the node); 0 when not known. See
  // Params::homing_done_min_matches.
  int32_t node_reference_matches = 0;
  Timestamp stamp{0};  // exposure time of the panorama
};

// Motor drives as the CiA 402 master sees them.
struct MotorInput {
  bool valid = false;
  bool operational = false;  // both wheel drives in OPERATION ENABLED
  bool fault = false;        // a drive reported FAULT, bus-off, or heartbeat lost
  uint16_t fault_code = 0;   // CiA 402 error code or driver code, for the log
  Timestamp stamp{0};
};

inline constexpr int kMaxCandidates = 4;

// Answer to an Effect::kLocalize request (matched by request_id).
struct LocalizationInput {
  uint32_t request_id = 0;  // 0: no answer yet
  bool accepted = false;    // r_second / r_best <= 0.7
  uint32_t node = kNoNode;  // the accepted node
  Pose2 node_pose;          // its stored map pose
  float rotation_rad = 0;   // current heading minus the node's stored heading
  bool rotation_valid = false;
  uint8_t num_candidates = 0;  // when not accepted: the best nodes, best first
  std::array<uint32_t, kMaxCandidates> candidates{};
  float ratio = 0;  // r_second / r_best
  // When not accepted: candidates[0] and candidates[1] are joined by an edge of the map or stored
  // close together (the robot is most likely between two neighbouring nodes that look alike,
  // e.g. in a doorway, or at a place the route passed twice).
  bool best_two_adjacent = false;
};

inline constexpr int kMaxRouteLegs = 32;

// One edge of the planned route, computed by the caller from Dijkstra over the map.
struct RouteLeg {
  uint32_t to_node = kNoNode;
  Pose2 target;                     // the node's stored map pose
  bool has_target_heading = false;  // align to target.theta_rad at the end of the leg
  bool has_departure_heading = false;
  double departure_heading_rad = 0;  // map frame; else ALIGNMENT faces the target
};

struct Route {
  uint32_t request_id = 0;  // the Effect::kPlanRoute request it answers
  bool found = false;       // false: no path in the graph
  uint32_t start_node = kNoNode;
  Pose2 start_pose;  // start node's stored map pose
  bool start_has_heading = false;
  uint8_t num_legs = 0;
  std::array<RouteLeg, kMaxRouteLegs> legs{};
};

enum class CommandKind : uint8_t {
  kNone,
  kStop,          // user stop: STOPPED from anywhere, wheels zero
  kResetFault,    // FAULT -> READY once the drives are healthy
  kStartMapping,  // READY/STOPPED -> MAPPING
  kAddNode,       // MAPPING: store a node here, connected to the previous one
  kNodeStored,    // storage's answer to Effect::kStoreNode
  kStopMapping,   // MAPPING -> READY
  kLocalize,      // READY/STOPPED -> LOCALIZING
  kGoto,          // READY/STOPPED -> (LOCALIZING ->) NAVIGATING
  kRoute,         // planner's answer to Effect::kPlanRoute
  kDrive,         // teleoperation for a bounded time (READY, STOPPED, MAPPING)
};

struct Command {
  CommandKind kind = CommandKind::kNone;
  uint32_t id = 0;  // caller's id, echoed in log events (reply correlation)
  // kStartMapping: extend the graph from `node` at `node_pose` (from_existing), else from the
  // localized node if known, else start a new graph with a first node here.
  // kGoto: goal `node`.
  // kNodeStored: `request_id` answered, `node` assigned, `ok`.
  bool from_existing = false;
  uint32_t node = kNoNode;
  Pose2 node_pose;
  uint32_t request_id = 0;
  bool ok = false;
  // kNodeStored when !ok: why, errno-style (ENODATA: the view has too few features to be a node,
  // EEXIST: the name is taken, EROFS/ENOSPC/EIO: the map file), 0 when unknown.
  int32_t error = 0;
  // kAddNode: the new node's name (NUL-terminated; "": the store names it node-<id>).
  char name[64] = {};
  // kDrive
  double drive_v_mps = 0;
  double drive_w_radps = 0;
  double drive_duration_s = 0;
  // kRoute
  Route route;
};

struct Inputs {
  OdometryInput odom;
  VisualInput visual;
  obstacle::ObstacleSnapshot obstacles;
  MotorInput motor;
  LocalizationInput localization;
  Command command;  // kind kNone when the queue was empty
};

static_assert(std::is_trivially_copyable_v<Inputs>);
static_assert(std::is_trivially_copyable_v<Command>);

}  // namespace omninav::sm
