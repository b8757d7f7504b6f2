// The navigation modes and phases of the paper (figures 3-5) and the reasons the state machine
// gives for what the wheels do. Names are the strings `omninav status` prints.
//
// Thread-safety: plain values and constexpr functions; any thread.
#pragma once

#include <cstdint>

namespace omninav::sm {

enum class Mode : uint8_t { kReady, kMapping, kLocalizing, kNavigating, kStopped, kFault };

// Sub-states of NAVIGATING. kPlanning waits for the route after a goto or a replan (wheels
// still); it is not one of the paper's phases but makes the wait visible.
enum class Phase : uint8_t {
  kNone,
  kPlanning,
  kAlignment,
  kGeneralPositioning,
  kObstacleAvoidance,
  kPoseStabilization,
};

// Why the machine is where it is / why the wheels are held. Latched in State::reason for the
// status line; the newest one wins.
enum class Reason : uint8_t {
  kNone,
  kUserStop,
  kMotorFault,
  kMotorNotReady,
  kMotorStatusStale,
  kOdometryStale,
  kCameraStale,
  kObstacleGridStale,
  kObstacleBlocked,
  kTooFewMatches,
  kCommandRejected,
  kNodeStorePending,
  kNodeStoreFailed,
  kLocalizationFailed,
  kLocalizationTimeout,
  kNoRoute,
  kPlanTimeout,
  kHomingFailed,
  kRelocalizeExhausted,
  kGoalReached,
};

constexpr const char* ModeName(Mode m) {
  switch (m) {
    case Mode::kReady:
      return "READY";
    case Mode::kMapping:
      return "MAPPING";
    case Mode::kLocalizing:
      return "LOCALIZING";
    case Mode::kNavigating:
      return "NAVIGATING";
    case Mode::kStopped:
      return "STOPPED";
    case Mode::kFault:
      return "FAULT";
  }
  return "?";
}

constexpr const char* PhaseName(Phase p) {
  switch (p) {
    case Phase::kNone:
      return "";
    case Phase::kPlanning:
      return "PLANNING";
    case Phase::kAlignment:
      return "ALIGNMENT";
    case Phase::kGeneralPositioning:
      return "GENERAL_POSITIONING";
    case Phase::kObstacleAvoidance:
      return "OBSTACLE_AVOIDANCE";
    case Phase::kPoseStabilization:
      return "POSE_STABILIZATION";
  }
  return "?";
}

constexpr const char* ReasonName(Reason r) {
  switch (r) {
    case Reason::kNone:
      return "";
    case Reason::kUserStop:
      return "user_stop";
    case Reason::kMotorFault:
      return "motor_fault";
    case Reason::kMotorNotReady:
      return "motor_not_ready";
    case Reason::kMotorStatusStale:
      return "motor_status_stale";
    case Reason::kOdometryStale:
      return "odometry_stale";
    case Reason::kCameraStale:
      return "camera_stale";
    case Reason::kObstacleGridStale:
      return "obstacle_grid_stale";
    case Reason::kObstacleBlocked:
      return "obstacle_blocked";
    case Reason::kTooFewMatches:
      return "too_few_matches";
    case Reason::kCommandRejected:
      return "command_rejected";
    case Reason::kNodeStorePending:
      return "node_store_pending";
    case Reason::kNodeStoreFailed:
      return "node_store_failed";
    case Reason::kLocalizationFailed:
      return "localization_failed";
    case Reason::kLocalizationTimeout:
      return "localization_timeout";
    case Reason::kNoRoute:
      return "no_route";
    case Reason::kPlanTimeout:
      return "plan_timeout";
    case Reason::kHomingFailed:
      return "homing_failed";
    case Reason::kRelocalizeExhausted:
      return "relocalize_exhausted";
    case Reason::kGoalReached:
      return "goal_reached";
  }
  return "?";
}

inline constexpr uint32_t kNoNode = 0xFFFFFFFFu;

}  // namespace omninav::sm
