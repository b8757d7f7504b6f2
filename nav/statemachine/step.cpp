#include "nav/statemachine/step.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

#include "nav/obstacle/path_queries.h"
#include "nav/statemachine/motion_laws.h"

namespace omninav::sm {
namespace {

using obstacle::Compose;
using obstacle::Inverse;
using obstacle::Twist;
using obstacle::WrapAngle;

// The homing frames (State::recent_errors, a ring): the newest frame's error and home vector,
// turned into the odometry frame by the heading it was seen at, are pushed; the error of the
// newest n (n <= the frames pushed) is read, see Params::homing_done_average_vectors.
void PushHomingFrame(State& s, const VisualInput& v, double odom_heading_rad) {
  const int i = s.recent_error_count % kMaxHomingAverageFrames;
  const double c = std::cos(odom_heading_rad), sn = std::sin(odom_heading_rad);
  s.recent_errors[i] = v.homing_error;
  s.recent_home_x[i] = static_cast<float>(c * double{v.home_vx} - sn * double{v.home_vy});
  s.recent_home_y[i] = static_cast<float>(sn * double{v.home_vx} + c * double{v.home_vy});
  ++s.recent_error_count;
}
double ErrorOfNewestFrames(const State& s, int n, bool of_mean_vector) {
  double sum = 0, x = 0, y = 0;
  for (int i = 1; i <= n; ++i) {
    const int k = (s.recent_error_count - i) % kMaxHomingAverageFrames;
    sum += double{s.recent_errors[k]};
    x += double{s.recent_home_x[k]};
    y += double{s.recent_home_y[k]};
  }
  return of_mean_vector ? std::hypot(x, y) / n : sum / n;
}

// The target of the current leg (or of the start-node stabilization when leg_index == -1).
struct Target {
  uint32_t node = kNoNode;
  Pose2 pose;
  bool has_heading = false;
  const RouteLeg* leg = nullptr;  // nullptr for the start node
  bool pass_through = false;      // not the goal: the start node or an intermediate node
};

Target CurrentTarget(const State& s) {
  Target t;
  if (s.leg_index < 0) {
    t.node = s.route.start_node;
    t.pose = s.route.start_pose;
    t.has_heading = s.route.start_has_heading;
    // Confirming an ambiguous localization only needs the robot where the view decides.
    t.pass_through = s.route.num_legs > 0 || s.confirm_node != kNoNode;
  } else if (s.leg_index < s.route.num_legs) {
    const RouteLeg& leg = s.route.legs[static_cast<size_t>(s.leg_index)];
    t.node = leg.to_node;
    t.pose = leg.target;
    t.has_heading = leg.has_target_heading;
    t.leg = &leg;
    t.pass_through = s.leg_index + 1 < s.route.num_legs;
  }
  return t;
}

// The point of the segment from (ax, ay) to (bx, by) nearest to (px, py).
struct Point {
  double x_m, y_m;
};
Point NearestOnSegment(double ax, double ay, double bx, double by, double px, double py) {
  const double lx = bx - ax, ly = by - ay;
  const double len2 = lx * lx + ly * ly;
  const double u =
      len2 < 1e-12 ? 0.0 : std::clamp(((px - ax) * lx + (py - ay) * ly) / len2, 0.0, 1.0);
  return Point{ax + u * lx, ay + u * ly};
}

bool Fresh(bool valid, Timestamp stamp, Timestamp now, double timeout_s) {
  return valid && ToSeconds(now - stamp) <= timeout_s;
}

// One step's working context: the output being built and the inputs, read-only.
class Stepper {
 public:
  Stepper(const State& prev, const Inputs& in, Timestamp now, const Params& p)
      : in_(in), now_(now), p_(p) {
    out_.state = prev;
  }

  StepOutput Run();

 private:
  State& s() { return out_.state; }
  void Log(Event ev, Reason reason = Reason::kNone, uint32_t node = kNoNode,
           uint32_t other = kNoNode) {
    Effect e;
    e.kind = EffectKind::kLogEvent;
    e.event = ev;
    e.reason = reason;
    e.mode = s().mode;
    e.phase = s().phase;
    e.node = node;
    e.other_node = other;
    e.command_id = in_.command.id;
    e.stamp = now_;
    Push(e);
  }
  void Push(const Effect& e) {
    if (!out_.effects.push(e)) {
      // Keep the last slot telling that something was lost.
      Effect& last = out_.effects.items[kMaxEffects - 1];
      last = Effect{};
      last.event = Event::kEffectsOverflow;
      last.stamp = now_;
    }
  }
  void Reject(Reason why) {
    s().reason = why;
    Log(Event::kCommandRejected, why);
  }

  void EnterMode(Mode m, Reason why) {
    const Phase was = s().phase;
    s().mode = m;
    s().reason = why;
    s().mode_since = now_;
    s().drive_active = false;
    s().confirm_node = kNoNode;
    if (m != Mode::kNavigating) EnterPhase(Phase::kNone);
    if (m == Mode::kFault) {
      // Remembered so that a reset can resume the mission: on odometry when it is still
      // trusted, else after relocalizing (the robot may have been pushed while the drives were
      // off).
      s().fault_goal_node = s().has_goal ? s().goal_node : kNoNode;
      s().fault_phase = s().has_goal ? was : Phase::kNone;
      // The drives may have moved unmeasured until they stopped (Params).
      s().odom_since_pin_m += p_.fault_untracked_travel_m;
    }
    if (m == Mode::kStopped || m == Mode::kFault || m == Mode::kReady) {
      s().fallback_node = kNoNode;
      s().disputed_node = kNoNode;
      s().on_recovery_route = false;
      s().skip_start_homing = false;
      s().rehome_goal = false;
      s().has_goal = false;
      s().pending_plan_request = 0;
      s().pending_localize_request = 0;
    }
  }
  void EnterPhase(Phase ph) {
    if (s().phase == Phase::kObstacleAvoidance && ph != Phase::kObstacleAvoidance) {
      s().last_avoid_side = s().avoid_side;
      s().last_avoid_end = now_;
    }
    // General positioning and the contour following it hands over to are one approach to the
    // target: its watchdogs run on across the hand-overs (see PositioningStalled).
    const bool same_approach =
        (s().phase == Phase::kGeneralPositioning && ph == Phase::kObstacleAvoidance) ||
        (s().phase == Phase::kObstacleAvoidance && ph == Phase::kGeneralPositioning);
    if (!same_approach) {
      s().approach_elapsed_s = 0;
      s().approach_best_m = std::numeric_limits<double>::infinity();
      s().approach_stalled_s = 0;
      const Pose2 m = Map();
      s().approach_from_x_m = m.x_m;
      s().approach_from_y_m = m.y_m;
    }
    // A new approach that starts in general positioning looks to both sides before it drives
    // off (Params::look_sides_rad); a hand-over back from contour following does not.
    if (!same_approach) s().look_sides_pending = ph == Phase::kGeneralPositioning;
    s().phase = ph;
    s().phase_since = now_;
    s().phase_elapsed_s = 0;
    s().hold_cycles = 0;
    s().settled = false;
    s().refine_s = 0;
    s().converged_cycles = 0;
    s().converged_frames = 0;
    s().recent_error_count = 0;
    s().certified_frames = 0;
    s().final_align = false;
    s().weak_arrival = false;
    s().weak_frames = 0;
    s().lost_s = 0;
    s().held_s = 0;
    s().avoid_elapsed_s = 0;
    s().blocked_wait_s = 0;
    s().returning_to_leash = false;
  }

  uint32_t NewRequest() {
    uint32_t id = s().next_request_id++;
    if (s().next_request_id == 0) s().next_request_id = 1;  // 0 means "no request"
    return id;
  }

  // Sets the correction so that the robot's current map pose is (x, y, theta).
  void Pin(double x, double y, double theta) {
    s().map_from_odom = Compose(Pose2{x, y, theta}, Inverse(in_.odom.pose));
    s().map_pose_known = true;
    s().odom_since_pin_m = 0;
    s().localized_node = kNoNode;
    s().fallback_node = kNoNode;
    s().homing_refused_node = kNoNode;
    s().disputed_node = kNoNode;
    s().on_recovery_route = false;
  }
  bool OdometryTrusted() const {
    return out_.state.map_pose_known && p_.odometry_trust_distance_m > 0 &&
           out_.state.odom_since_pin_m <= p_.odometry_trust_distance_m;
  }
  Pose2 Map() const { return MapPose(out_.state, in_.odom.pose); }
  // Homing settled, but trusted odometry puts the robot too far from the target to believe it
  // (Params::homing_odometry_check_m). Not while confirming an ambiguous localization: there the
  // map pose is not the robot's; nor onto the node a localization's pin put the robot on from
  // wherever it stood (apartment roam, seed 5: accepted 0.8 m from node 17, homing onto it
  // then travelled 0.7 m and was refused, and the robot lost the way to its goal).
  bool SettledOffOdometry(const Target& t) const {
    if (out_.state.confirm_node != kNoNode || t.node == out_.state.localized_node ||
        !OdometryTrusted())
      return false;
    return FarFromOdometry(t.pose, p_.homing_odometry_check_m);
  }
  // Whether `node_pose` is farther from the odometry map pose than base_m + the drift allowance
  // (homing_odometry_check_per_m per metre since the pin).
  bool FarFromOdometry(const Pose2& node_pose, double base_m) const {
    const Pose2 m = Map();
    const double bound = base_m + p_.homing_odometry_check_per_m * out_.state.odom_since_pin_m;
    return std::hypot(node_pose.x_m - m.x_m, node_pose.y_m - m.y_m) > bound;
  }
  // An accepted localization that trusted odometry puts too far away to believe at once
  // (Params::localize_odometry_check_m); not the node a disputed answer already homed to.
  bool LocalizationDisputed(const LocalizationInput& r) const {
    if (!odom_fresh_ || !OdometryTrusted() || r.node == out_.state.disputed_node) return false;
    return FarFromOdometry(r.node_pose, p_.localize_odometry_check_m);
  }

  void HandleCommand();
  void StartMapping(const Command& c);
  void AddNode();
  void StartLocalizing();
  // StartLocalizing on a mission: the goal survives, so an accepted answer replans to it.
  void RelocalizeKeepingGoal();
  void StartPlanning(bool from_pose = false);
  void StartPlanningFromPose();
  // Lost recovery: on a mission, with odometry's guess of the pose and recoveries left for this
  // goal, drive on that guess into the graph at the nearest node and along its edges
  // (StartPlanningFromPose). False, and nothing done, otherwise.
  bool TryLostRecovery(Reason why);
  // The positive matches a view of the node needs to certify arrival (Params).
  int DoneMinMatches(const VisualInput& v) const;
  void RequestLocalization();
  // ResetFault: resumes the interrupted leg on the odometry map pose; false (nothing done) when
  // odometry is no longer trusted or the fault did not interrupt a motion phase.
  bool ResumeLegOnOdometry(uint32_t goal);
  void ConfirmByHoming(const LocalizationInput& r);
  void AcceptRoute(const Route& r);
  // `approach_stalled`: general positioning / contour following made no progress (a corner, a
  // blocked doorway), as opposed to homing not seeing its node.
  void HomingFailed(const Target& t, bool approach_stalled = false);
  // The target is reached: the next leg, or the goal. `pin`: the map pose is put on the node
  // (not after an arrival on a weak view, which did not measure it).
  void LegDone(const Target& t, bool pin = true);
  // Whether a stop whose view stayed weak is reached on odometry (Params::homing_weak_view_*).
  bool WeakViewArrival(const Target& t) const;
  // Whether a stop that has not settled is settled on the mean of many frames
  // (Params::homing_plateau_*), `v` the newest view of the stop's node.
  bool OnPlateau(const Target& t, const VisualInput& v) const;

  Twist RunMode();
  Twist RunLocalizing();
  Twist RunPlanning();
  Twist RunAlignment(const Target& t);
  Twist RunGeneralPositioning(const Target& t);
  Twist RunObstacleAvoidance(const Target& t);
  // Contour following has led the robot beyond Params::contour_leash_m of the approach's line.
  bool OffTheLeash(const Target& t) const;
  // The farthest off the approach's line a round that began `entry_offset_m` off may lead
  // (infinity: no leash on this leg).
  double LeashLimit(double entry_offset_m) const;
  // Whether the approach began within contour_leash_m of its leg's taught edge (the segment
  // from the node before it to its target). A route replanned from wherever the robot stood
  // when its node was not recognised (State::fallback_node) leaves from there, not from a node:
  // its first line may run through a wall, as the lost robot's does, and is no edge to leash to
  // (apartment roam, seed 2, target 157: relocalized in the bare bedroom 1.7 m from node 6, the
  // leash measured from a line through the bedroom's wall turned every round back, and the
  // robot paced the wall for 65 s).
  bool ApproachOnTaughtEdge() const;
  // GENERAL_POSITIONING beyond that limit and blocked: the command back toward the line
  // (State::returning_to_leash), or a hold where that way is blocked too.
  Twist ReturnToLeash(const Target& t);
  // Distance of the map pose from the approach's line (from approach_from to the target).
  double LeashOffset(const Target& t) const;
  Twist RunPoseStabilization(const Target& t);
  // GENERAL_POSITIONING's exits toward POSE_STABILIZATION; true if it switched.
  bool ArrivalSwitch(const Target& t, double distance_m);
  // Watchdogs of the approach (general positioning + contour following); true if it failed.
  bool PositioningStalled(const Target& t, double distance_m);
  bool TargetDirectionClear(const Target& t, double distance_m) const;
  // The robot's corridor is free for need_m straight toward the map point (x_m, y_m).
  bool ClearToward(double x_m, double y_m, double need_m) const;
  // Distance along the arc of `t` to the first obstacle in the corridor (kNoObstacle if none
  // within the look-ahead); from inside the margin, in the body's own sweep.
  double ClearDistance(Twist t) const;
  // Scales v by the grid's clearance along the (v, w) arc; holds a start until the head looked
  // along the arc (Params::look_before_start_rad).
  Twist ConstrainByGrid(Twist t);
  Twist BendAwayFromContour(Twist contour_cmd) const;
  // The map heading the view measures on target t's node (its stored heading plus the panoramas'
  // rotation), if the view is of that node and within pin_heading_max_correction_rad of the map
  // heading; nullopt otherwise (the map heading is then the likelier one).
  std::optional<double> ViewHeading(const Target& t) const;

  void Finish(Twist cmd, const State& prev);

  const Inputs& in_;
  const Timestamp now_;
  const Params& p_;
  StepOutput out_;
  double dt_ = 0;
  bool odom_fresh_ = false;
  bool motor_ok_ = false;
  Reason motor_hold_ = Reason::kNone;
  bool grid_fresh_ = false;
  // Set when a start is held to look first: the head's pan target for the held arc.
  std::optional<double> look_pan_rad_;
};

StepOutput Stepper::Run() {
  const State prev = out_.state;
  dt_ = s().started ? std::clamp(ToSeconds(now_ - s().last_step), 0.0, p_.max_step_dt_s) : 0.0;
  if (!s().started) {
    s().mode_since = now_;
    s().phase_since = now_;
  }
  s().started = true;
  s().last_step = now_;
  ++s().steps;

  odom_fresh_ = Fresh(in_.odom.valid, in_.odom.stamp, now_, p_.odom_timeout_s);
  if (odom_fresh_) {
    s().odom_since_pin_m += std::fabs(in_.odom.v_mps) * dt_;
    s().odom_since_node_m += std::fabs(in_.odom.v_mps) * dt_;
  }
  grid_fresh_ = Fresh(in_.obstacles.valid, in_.obstacles.stamp, now_, p_.obstacle_timeout_s);
  if (grid_fresh_ && p_.side_limit_speed_mps > 0 && p_.side_limit_hold_s > 0 &&
      obstacle::NearestInSector(in_.obstacles, in_.odom.pose, -M_PI, M_PI, p_.side_limit_range_m,
                                obstacle::CellKind::kMoving) < p_.side_limit_range_m) {
    // Every cycle, whatever the phase: someone came up while the robot aligned or homed.
    s().moving_near = in_.obstacles.stamp;
  }
  const bool motor_fresh = Fresh(in_.motor.valid, in_.motor.stamp, now_, p_.motor_timeout_s);
  motor_ok_ = motor_fresh && in_.motor.operational && !in_.motor.fault;
  motor_hold_ = !motor_fresh             ? Reason::kMotorStatusStale
                : in_.motor.fault        ? Reason::kMotorFault
                : !in_.motor.operational ? Reason::kMotorNotReady
                                         : Reason::kNone;

  // A fault beats everything, then the user's stop, then the other commands.
  if (in_.motor.valid && in_.motor.fault && s().mode != Mode::kFault) {
    EnterMode(Mode::kFault, Reason::kMotorFault);
  }
  HandleCommand();

  const Twist cmd = RunMode();
  Finish(cmd, prev);
  return out_;
}

void Stepper::HandleCommand() {
  const Command& c = in_.command;
  if (c.kind == CommandKind::kNone) return;
  // Any command but the storage/planner answers ends a teleoperation drive.
  if (c.kind != CommandKind::kNodeStored && c.kind != CommandKind::kRoute) {
    s().drive_active = false;
  }
  const Mode m = s().mode;
  const bool idle = m == Mode::kReady || m == Mode::kStopped;
  switch (c.kind) {
    case CommandKind::kNone:
      return;
    case CommandKind::kStop:
      if (m != Mode::kFault) EnterMode(Mode::kStopped, Reason::kUserStop);
      return;
    case CommandKind::kResetFault:
      if (m != Mode::kFault) return;
      if (!in_.motor.valid || in_.motor.fault) return Reject(Reason::kMotorFault);
      if (p_.resume_goal_after_fault && s().fault_goal_node != kNoNode) {
        const uint32_t goal = s().fault_goal_node;
        s().fault_goal_node = kNoNode;
        if (ResumeLegOnOdometry(goal)) return;
        s().has_goal = true;
        s().goal_node = goal;
        s().map_pose_known = false;  // where are we? relocalize, then replan
        s().current_node = kNoNode;
        return StartLocalizing();
      }
      EnterMode(Mode::kReady, Reason::kNone);
      return;
    case CommandKind::kStartMapping:
      if (!idle) return Reject(Reason::kCommandRejected);
      return StartMapping(c);
    case CommandKind::kAddNode:
      if (m != Mode::kMapping) return Reject(Reason::kCommandRejected);
      return AddNode();
    case CommandKind::kNodeStored:
      if (c.request_id == 0 || c.request_id != s().pending_store_request) return;
      s().pending_store_request = 0;
      if (c.ok) {
        s().previous_node = c.node;
        s().current_node = c.node;
        s().odom_since_node_m = 0;
        Log(Event::kNodeStored, Reason::kNone, c.node);
      } else {
        s().reason = Reason::kNodeStoreFailed;
        Log(Event::kNodeStoreFailed, Reason::kNodeStoreFailed);
      }
      return;
    case CommandKind::kStopMapping:
      if (m != Mode::kMapping) return Reject(Reason::kCommandRejected);
      EnterMode(Mode::kReady, Reason::kNone);
      return;
    case CommandKind::kLocalize:
      if (!idle) return Reject(Reason::kCommandRejected);
      s().has_goal = false;
      return StartLocalizing();
    case CommandKind::kGoto:
      if (!idle || c.node == kNoNode) return Reject(Reason::kCommandRejected);
      s().has_goal = true;
      s().goal_node = c.node;
      s().relocalize_attempts = 0;
      s().lost_recoveries = 0;
      if (s().map_pose_known && s().current_node != kNoNode) return StartPlanning();
      return StartLocalizing();
    case CommandKind::kRoute:
      if (m != Mode::kNavigating || s().phase != Phase::kPlanning || c.route.request_id == 0 ||
          c.route.request_id != s().pending_plan_request) {
        return Reject(Reason::kCommandRejected);  // a late or unexpected answer
      }
      return AcceptRoute(c.route);
    case CommandKind::kDrive: {
      const bool ok_mode = idle || m == Mode::kMapping;
      const bool ok_args = std::isfinite(c.drive_v_mps) && std::isfinite(c.drive_w_radps) &&
                           c.drive_duration_s > 0 && c.drive_duration_s <= p_.drive_max_duration_s;
      if (!ok_mode || !ok_args) return Reject(Reason::kCommandRejected);
      if (m == Mode::kStopped) EnterMode(Mode::kReady, Reason::kNone);
      s().drive_active = true;
      s().drive.v_mps = std::clamp(c.drive_v_mps, -p_.max_speed_mps, p_.max_speed_mps);
      s().drive.w_radps = std::clamp(c.drive_w_radps, -p_.max_turn_radps, p_.max_turn_radps);
      s().drive_until = now_ + FromSeconds(c.drive_duration_s);
      return;
    }
  }
}

void Stepper::StartMapping(const Command& c) {
  EnterMode(Mode::kMapping, Reason::kNone);
  s().pending_store_request = 0;
  s().odom_since_node_m = 0;
  if (c.from_existing && c.node != kNoNode) {
    // Extend the graph from a known node the robot stands at.
    if (!odom_fresh_) {
      EnterMode(Mode::kReady, Reason::kOdometryStale);
      return Reject(Reason::kOdometryStale);
    }
    Pin(c.node_pose.x_m, c.node_pose.y_m, c.node_pose.theta_rad);
    s().previous_node = c.node;
    s().current_node = c.node;
    return;
  }
  if (s().map_pose_known && s().current_node != kNoNode) {
    s().previous_node = s().current_node;  // extend from where the robot last was pinned
    s().odom_since_node_m = s().odom_since_pin_m;
    return;
  }
  // A new graph: its first node is here, and the map frame is this odometry frame.
  s().previous_node = kNoNode;
  s().map_from_odom = Pose2{};
  s().map_pose_known = true;
  AddNode();
}

void Stepper::AddNode() {
  if (s().pending_store_request != 0) return Reject(Reason::kNodeStorePending);
  if (!odom_fresh_) return Reject(Reason::kOdometryStale);
  Effect e;
  e.kind = EffectKind::kStoreNode;
  e.request_id = NewRequest();
  e.node = s().previous_node;
  e.pose = Map();
  e.travelled_m = s().odom_since_node_m;
  e.command_id = in_.command.id;
  if (in_.command.kind == CommandKind::kAddNode)
    std::memcpy(e.name, in_.command.name, sizeof(e.name));
  e.mode = s().mode;
  e.stamp = now_;
  s().pending_store_request = e.request_id;
  Push(e);
}

void Stepper::StartLocalizing() {
  EnterMode(Mode::kLocalizing, Reason::kNone);
  RequestLocalization();
}

void Stepper::RequestLocalization() {
  s().localize_retry_in_s = 0;
  Effect e;
  e.kind = EffectKind::kLocalize;
  e.request_id = NewRequest();
  e.mode = s().mode;
  e.stamp = now_;
  s().pending_localize_request = e.request_id;
  s().localize_elapsed_s = 0;
  Push(e);
}

void Stepper::StartPlanning(bool from_pose) {
  const bool keep_goal = s().has_goal;
  const uint32_t goal = s().goal_node;
  EnterMode(Mode::kNavigating, Reason::kNone);
  EnterPhase(Phase::kPlanning);
  s().has_goal = keep_goal;
  s().goal_node = goal;
  Effect e;
  e.kind = EffectKind::kPlanRoute;
  e.request_id = NewRequest();
  e.node = from_pose ? kNoNode : s().current_node;
  e.other_node = s().goal_node;
  if (from_pose) e.pose = Map();
  e.mode = s().mode;
  e.phase = s().phase;
  e.stamp = now_;
  s().pending_plan_request = e.request_id;
  s().plan_elapsed_s = 0;
  Push(e);
}

void Stepper::StartPlanningFromPose() {
  // The planner answers with a route whose first leg goes to the start node it chose near
  // this pose, driven from here on odometry (no start homing: the robot is not at that node).
  s().current_node = kNoNode;
  StartPlanning(/*from_pose=*/true);
  s().skip_start_homing = true;
  s().on_recovery_route = true;
}

int Stepper::DoneMinMatches(const VisualInput& v) const {
  if (v.node_reference_matches <= 0) return p_.homing_min_matches;
  const int relative = static_cast<int>(
      std::ceil(p_.homing_done_reference_fraction * static_cast<double>(v.node_reference_matches)));
  return std::max(p_.homing_min_matches, std::min(p_.homing_done_min_matches, relative));
}

bool Stepper::TryLostRecovery(Reason why) {
  if (!s().has_goal || !s().map_pose_known || !odom_fresh_ ||
      s().lost_recoveries >= p_.lost_recovery_max_attempts)
    return false;
  ++s().lost_recoveries;
  s().relocalize_attempts = 0;
  // Whatever was being confirmed or fallen back to is moot: the route starts from the guess.
  s().disputed_node = kNoNode;
  s().fallback_node = kNoNode;
  Log(Event::kLostRecovery, why);  // the reason is the event's: planning clears State::reason
  StartPlanningFromPose();
  return true;
}

void Stepper::RelocalizeKeepingGoal() {
  const uint32_t goal = s().goal_node;
  StartLocalizing();
  s().has_goal = true;
  s().goal_node = goal;
}

bool Stepper::ResumeLegOnOdometry(uint32_t goal) {
  const Phase ph = s().fault_phase;
  s().fault_phase = Phase::kNone;
  const bool motion = ph == Phase::kAlignment || ph == Phase::kGeneralPositioning ||
                      ph == Phase::kObstacleAvoidance || ph == Phase::kPoseStabilization;
  const bool leg_valid = s().leg_index >= -1 && s().leg_index < s().route.num_legs;
  if (!motion || !leg_valid || !odom_fresh_ || !OdometryTrusted()) return false;
  // The route and leg survived in the state; the graph cannot change while in FAULT.
  EnterMode(Mode::kNavigating, Reason::kNone);
  s().has_goal = true;
  s().goal_node = goal;
  // Contour following restarts from GENERAL_POSITIONING, which turns to the target first.
  EnterPhase(ph == Phase::kObstacleAvoidance ? Phase::kGeneralPositioning : ph);
  Log(Event::kFaultResumed, Reason::kNone, CurrentTarget(s()).node);
  return true;
}

void Stepper::ConfirmByHoming(const LocalizationInput& r) {
  const uint32_t goal = s().goal_node;
  EnterMode(Mode::kNavigating, Reason::kLocalizationFailed);
  s().has_goal = true;
  s().goal_node = goal;
  // A route of just its start node: POSE_STABILIZATION onto the candidate (leg -1), no heading.
  Route only;
  only.found = true;
  only.start_node = r.node;
  only.start_pose = r.node_pose;
  s().route = only;
  s().leg_index = -1;
  EnterPhase(Phase::kPoseStabilization);
  s().confirm_node = r.node;
  Log(Event::kConfirmByHoming, Reason::kLocalizationFailed, r.node, r.candidates[1]);
}

void Stepper::AcceptRoute(const Route& r) {
  s().pending_plan_request = 0;
  if (!r.found || r.num_legs > kMaxRouteLegs) {
    EnterMode(Mode::kReady, Reason::kNoRoute);
    return;
  }
  s().route = r;
  if (s().route.start_node == kNoNode) s().route.start_node = s().current_node;
  // After a failure passed on odometry the robot is not at the start node: no start homing.
  // When homing failed at the goal it is homed onto again, with its heading.
  const bool rehome = s().rehome_goal && s().route.start_node == s().goal_node;
  // A route that starts at the goal ends there: its stabilization is the goal's, heading
  // included (a retried goto from the goal node was reported reached 150 deg off its heading).
  if (s().route.start_node == s().goal_node) s().route.start_has_heading = true;
  s().leg_index = rehome || (p_.stabilize_at_start && !s().skip_start_homing) ? -1 : 0;
  s().skip_start_homing = false;
  s().rehome_goal = false;
  if (s().leg_index == 0 && r.num_legs == 0) {
    s().current_node = s().goal_node;
    Log(Event::kGoalReached, Reason::kGoalReached, s().goal_node);
    EnterMode(Mode::kReady, Reason::kGoalReached);
    return;
  }
  EnterPhase(s().leg_index < 0 ? Phase::kPoseStabilization : Phase::kAlignment);
}

void Stepper::HomingFailed(const Target& t, bool approach_stalled) {
  const uint32_t node = t.node;
  Log(Event::kHomingFailed, Reason::kHomingFailed, node);
  // Homing onto an ambiguous candidate failed: nothing is known about the pose; localize again.
  const bool confirming = s().confirm_node != kNoNode;
  // Not after a stalled approach: the next node lies beyond whatever stopped the robot reaching
  // this one, so skipping to it would lead it into the same corner; relocalizing and replanning
  // starts it again from a node it can see.
  // On the lost robot's route, odometry is the guess the whole route is driven on anyway: a
  // node whose homing fails there is passed the same way, along the graph's edge to the next
  // (homing onto a bare node from where a 0.5 m-off guess had put the robot failed twice in a
  // row in the apartment, and the robot gave up).
  const bool guessing = s().on_recovery_route && !confirming;
  if (t.pass_through && !confirming && !approach_stalled && (OdometryTrusted() || guessing)) {
    // Homing at a node the route only passes was to re-anchor odometry; odometry is still good
    // enough to drive on to the next node, whose homing anchors it again. (Relocalizing here
    // would ask the camera that just failed to see this place.)
    s().current_node = node;
    ++s().leg_index;
    EnterPhase(Phase::kAlignment);
    return;
  }
  ++s().relocalize_attempts;
  if (s().relocalize_attempts > p_.relocalize_max_attempts) {
    // Homing and localization both failed here every time: at night in the apartment the robot
    // stood 3 m from its goal, its odometry pose right, and retried the same view until the
    // goal was given up (homing onto the fallback node saw 7-11 matches, localization stayed
    // ambiguous). Moving on the odometry guess along the graph to other nodes gives new views.
    if (TryLostRecovery(Reason::kHomingFailed)) return;
    EnterMode(Mode::kReady, Reason::kRelocalizeExhausted);
    return;
  }
  // Relocalize (the node we believed in may have moved or be occluded), then replan.
  // Confirming a disputed localization: the odometry pose was never shown wrong.
  const bool trusted = (!confirming || s().disputed_node != kNoNode) && OdometryTrusted();
  RelocalizeKeepingGoal();
  s().reason = Reason::kHomingFailed;
  s().current_node = kNoNode;
  // With trusted odometry the replan starts from the node homing was at if localization
  // cannot tell the place either (see RunLocalizing). Untrusted, the odometry pose is still the
  // lost recovery's guess; only an unmeasured motion (fault, stale odometry) discards it.
  if (s().disputed_node != kNoNode) {
    // The robot never stood at the disputed node: the fallback stays the node it last stood
    // at, and a second answer naming the disputed node is disputed again.
    s().disputed_node = kNoNode;
    if (!trusted) s().fallback_node = kNoNode;
  } else {
    s().fallback_node = trusted ? node : kNoNode;
  }
}

bool Stepper::OnPlateau(const Target& t, const VisualInput& v) const {
  const State& st = out_.state;
  const int n = p_.homing_plateau_frames;
  if (p_.homing_plateau_after_s <= 0 || t.pass_through ||
      st.phase_elapsed_s < p_.homing_plateau_after_s || st.certified_frames < n ||
      st.recent_error_count < n)
    return false;
  const int max_reference = p_.homing_plateau_max_reference_matches;
  if (max_reference > 0 &&
      (v.node_reference_matches <= 0 || v.node_reference_matches >= max_reference))
    return false;
  return ErrorOfNewestFrames(st, n, /*of_mean_vector=*/false) <= p_.homing_done_exit_error &&
         ErrorOfNewestFrames(st, n, /*of_mean_vector=*/true) <= p_.homing_done_enter_error;
}

bool Stepper::WeakViewArrival(const Target& t) const {
  // Only a stop (a pass-through node's failure is passed on odometry anyway), and never while
  // confirming a localization (the map pose is not the robot's there).
  const State& st = out_.state;
  if (p_.homing_weak_view_min_matches <= 0 || t.pass_through || st.confirm_node != kNoNode ||
      !OdometryTrusted())
    return false;
  const int frames = p_.homing_done_average_frames;
  if (st.weak_frames < frames) return false;
  // Onto the node a localization pinned the robot to, from wherever it stood, odometry's check
  // below says nothing (it is on the node by construction): the view's own error is the only
  // measure, so it must be down to the settling threshold, not the looser exit one. Why: at the
  // apartment's bare bedroom node 15 (17 matches at teaching, 7-19 on the spot; session 19, seed
  // 1, target 189) the robot stood on the node, 2-3 cm off, with the view's error 0.004-0.06; a
  // localization there accepted node 15, and from then on the weak view was refused, homing
  // failed again and again, and the target timed out with the robot on it. (With this rule the
  // weak view was taken there, but too late for that target's time budget.)
  const double limit =
      t.node == st.localized_node ? p_.homing_done_enter_error : p_.homing_done_exit_error;
  if (ErrorOfNewestFrames(st, frames, p_.homing_done_average_vectors) > limit) return false;
  const Pose2 m = Map();
  return std::hypot(t.pose.x_m - m.x_m, t.pose.y_m - m.y_m) <= p_.homing_weak_view_odometry_m;
}

void Stepper::LegDone(const Target& t, bool pin) {
  if (s().confirm_node != kNoNode) {
    // Homing converged on the ambiguous candidate. That is no proof of the place: localize
    // again here, and only an answer passing the ratio test sets the node and map pose.
    RelocalizeKeepingGoal();
    return;
  }
  // Homing put the robot on the node: absorb the odometry drift into the correction, the
  // heading's too. The panoramas' relative rotation, measured on the node where there is no
  // parallax, is the heading's best measure; keeping the odometry heading at nodes passed
  // through carried a localization's heading error (18 deg from a view 0.8 m off the node, in the
  // kill -9 fault run) along the whole route, and 3 m later homing that truly arrived was
  // refused as disagreeing with odometry by 0.7 m.
  const VisualInput& v = in_.visual;
  double theta = Map().theta_rad;
  if (v.rotation_valid && v.node == t.node) {
    theta = ViewHeading(t).value_or(theta);
  } else if (t.has_heading && s().final_align) {
    theta = t.pose.theta_rad;
  }
  if (pin) Pin(t.pose.x_m, t.pose.y_m, theta);
  s().current_node = t.node;
  Log(Event::kLegDone, Reason::kNone, t.node);
  ++s().leg_index;
  if (s().leg_index >= s().route.num_legs) {
    Log(Event::kGoalReached, Reason::kGoalReached, t.node);
    EnterMode(Mode::kReady, Reason::kGoalReached);
    return;
  }
  EnterPhase(Phase::kAlignment);
}

Twist Stepper::RunMode() {
  s().hold = Reason::kNone;
  switch (s().mode) {
    case Mode::kReady:
    case Mode::kStopped:
    case Mode::kMapping:
      if (s().drive_active) {
        if (now_ >= s().drive_until) {
          s().drive_active = false;
          return {};
        }
        return {s().drive.v_mps, s().drive.w_radps};
      }
      return {};
    case Mode::kFault:
      return {};
    case Mode::kLocalizing:
      return RunLocalizing();
    case Mode::kNavigating:
      break;
  }
  if (s().phase == Phase::kPlanning) return RunPlanning();
  const Target t = CurrentTarget(s());
  // The motion phases need fresh odometry and healthy drives; while either is missing the
  // wheels are held and the phase's timers stand still.
  if (!odom_fresh_) {
    s().hold = Reason::kOdometryStale;
    return {};
  }
  if (!motor_ok_) {
    s().hold = motor_hold_;
    return {};
  }
  switch (s().phase) {
    case Phase::kAlignment:
      return RunAlignment(t);
    case Phase::kGeneralPositioning:
      return RunGeneralPositioning(t);
    case Phase::kObstacleAvoidance:
      return RunObstacleAvoidance(t);
    case Phase::kPoseStabilization:
      return RunPoseStabilization(t);
    case Phase::kNone:
    case Phase::kPlanning:
      break;
  }
  return {};
}

Twist Stepper::RunLocalizing() {
  const LocalizationInput& r = in_.localization;
  if (r.request_id != 0 && r.request_id == s().pending_localize_request) {
    s().pending_localize_request = 0;
    const bool disputed =
        r.accepted && r.node != kNoNode && s().has_goal && LocalizationDisputed(r);
    if (disputed && s().relocalize_attempts < p_.relocalize_max_attempts) {
      // Home to the node the view named and look again from there; if homing fails the
      // odometry pose is kept (HomingFailed), as nothing proved it wrong.
      ++s().relocalize_attempts;
      ConfirmByHoming(r);
      s().disputed_node = r.node;
      s().reason = Reason::kNone;
      Log(Event::kLocalizationDisputed, Reason::kNone, r.node);
      return {};
    }
    // Out of attempts, a disputed answer counts as a failed one: trusted odometry stands.
    if (r.accepted && r.node != kNoNode && !disputed) {
      if (!odom_fresh_) {
        // Cannot anchor the map without odometry; keep the node, not the pose.
        s().map_pose_known = false;
      } else {
        const double heading = r.rotation_valid
                                   ? WrapAngle(r.node_pose.theta_rad + double{r.rotation_rad})
                                   : (s().map_pose_known ? Map().theta_rad : r.node_pose.theta_rad);
        Pin(r.node_pose.x_m, r.node_pose.y_m, heading);
        s().localized_node = r.node;
      }
      s().current_node = r.node;
      Log(Event::kLocalized, Reason::kNone, r.node);
      if (s().has_goal && s().map_pose_known) {
        StartPlanning();
      } else {
        EnterMode(Mode::kReady, odom_fresh_ ? Reason::kNone : Reason::kOdometryStale);
      }
    } else {
      Log(Event::kLocalizationFailed, Reason::kLocalizationFailed,
          r.num_candidates > 0 ? r.candidates[0] : kNoNode,
          r.num_candidates > 1 ? r.candidates[1] : kNoNode);
      if (s().has_goal && s().fallback_node != kNoNode && OdometryTrusted()) {
        // Odometry still knows where we are: replan from the node homing failed at. At the
        // goal itself that homes onto it again (start stabilization); elsewhere the route
        // leaves from the odometry pose.
        s().current_node = s().fallback_node;
        s().fallback_node = kNoNode;
        s().reason = Reason::kLocalizationFailed;
        StartPlanning();
        s().skip_start_homing = s().current_node != s().goal_node;
        s().rehome_goal = s().current_node == s().goal_node;
      } else if (s().has_goal && p_.confirm_ambiguous_by_homing && r.best_two_adjacent &&
                 r.node != kNoNode && r.num_candidates >= 2 &&
                 s().relocalize_attempts < p_.relocalize_max_attempts) {
        // Between two neighbouring nodes that look alike: go to the likelier one and look
        // again from there (counts as an attempt, so a place that never decides gives up).
        ++s().relocalize_attempts;
        ConfirmByHoming(r);
      } else if (s().has_goal && s().relocalize_attempts < p_.relocalize_max_attempts) {
        // On a mission: ask again (people may have been in the way of the panorama), on a
        // later frame: asked at once, the answer came from the same panorama, and three
        // attempts were spent in 0.06 s (apartment roam).
        ++s().relocalize_attempts;
        s().localize_retry_in_s = p_.relocalize_retry_delay_s;
        s().reason = Reason::kLocalizationFailed;
      } else if (TryLostRecovery(Reason::kLocalizationFailed)) {
        // Nothing here is recognised, and giving up leaves the robot in that place for every
        // later goal (the apartment's bare bedroom took the last 75 targets of a 100-target
        // roam). Odometry since the last pin is still the best guess of the pose: drive on it
        // into the graph at the node nearest that guess and along its edges, homing where the
        // view allows (Effect::kPlanRoute from a pose).
      } else {
        EnterMode(Mode::kReady, Reason::kLocalizationFailed);
      }
    }
    return {};
  }
  if (s().pending_localize_request == 0) {
    s().localize_retry_in_s -= dt_;
    if (s().localize_retry_in_s <= 0) RequestLocalization();
    return {};
  }
  s().localize_elapsed_s += dt_;
  if (s().localize_elapsed_s > p_.localize_timeout_s) {
    EnterMode(Mode::kReady, Reason::kLocalizationTimeout);
  }
  return {};
}

Twist Stepper::RunPlanning() {
  s().plan_elapsed_s += dt_;
  if (s().plan_elapsed_s > p_.plan_timeout_s) EnterMode(Mode::kReady, Reason::kPlanTimeout);
  return {};
}

Twist Stepper::RunAlignment(const Target& t) {
  const Pose2 m = Map();
  const double heading = t.leg && t.leg->has_departure_heading
                             ? t.leg->departure_heading_rad
                             : std::atan2(t.pose.y_m - m.y_m, t.pose.x_m - m.x_m);
  const double err = WrapAngle(heading - m.theta_rad);
  s().phase_elapsed_s += dt_;
  if (std::fabs(err) <= p_.align_tolerance_rad) {
    if (++s().hold_cycles >= p_.align_hold_cycles) EnterPhase(Phase::kGeneralPositioning);
    return {};
  }
  s().hold_cycles = 0;
  if (s().phase_elapsed_s > p_.align_timeout_s) {
    Log(Event::kAlignmentTimeout, Reason::kNone, t.node);
    EnterPhase(Phase::kGeneralPositioning);
    return {};
  }
  return {0, TurnCommand(err, p_.align_gain_per_s, p_.align_min_turn_radps, p_.max_turn_radps)};
}

bool Stepper::ArrivalSwitch(const Target& t, double distance_m) {
  const VisualInput& v = in_.visual;
  const bool seen = Fresh(v.valid, v.stamp, now_, p_.camera_timeout_s) && v.node == t.node &&
                    v.positive_matches >= p_.gp_switch_min_matches &&
                    double{v.match_ratio} >= p_.gp_switch_min_ratio &&
                    distance_m <= p_.gp_match_switch_max_distance_m &&
                    s().homing_refused_node != t.node;
  if (distance_m <= p_.gp_arrival_bound_m || seen) {
    EnterPhase(Phase::kPoseStabilization);
    return true;
  }
  return false;
}

double Stepper::ClearDistance(Twist t) const {
  const double d = obstacle::DistanceAlongArc(in_.obstacles, in_.odom.pose, t.v_mps, t.w_radps,
                                              p_.corridor_half_width_m(), p_.obstacle_lookahead_m);
  if (d > 0) return d;
  // Already closer than the margin to something beside the robot (in a doorway, along a wall):
  // every forward arc's corridor starts blocked, whatever the turn rate, and the robot would
  // stand there for good. The margin is for planning; from inside it only the body's own sweep
  // must be free.
  return obstacle::DistanceAlongArc(in_.obstacles, in_.odom.pose, t.v_mps, t.w_radps,
                                    p_.robot_radius_m, p_.obstacle_lookahead_m);
}

Twist Stepper::ConstrainByGrid(Twist t) {
  const obstacle::ObstacleSnapshot& g = in_.obstacles;
  if (g.view_known && p_.look_sides_rad > 0) {
    // Which side the newest frame looked to, from where the robot heads now (both in the
    // odometry frame, so a turn since exposure is accounted for).
    const double rel = WrapAngle(g.view_heading_rad - in_.odom.pose.theta_rad);
    const double reach = p_.look_sides_rad - std::max(0.0, p_.look_before_start_rad);
    if (rel <= -reach) {
      s().looked_right = g.stamp;
      s().looked_right_heading_rad = in_.odom.pose.theta_rad;
    }
    if (rel >= reach) {
      s().looked_left = g.stamp;
      s().looked_left_heading_rad = in_.odom.pose.theta_rad;
    }
  }
  if (t.v_mps <= 0) return t;
  const bool starting =
      g.view_known &&
      (s().phase == Phase::kGeneralPositioning || s().phase == Phase::kObstacleAvoidance) &&
      s().last_command.v_mps < p_.look_start_speed_mps;
  if (starting && p_.look_sides_rad > 0 && s().look_sides_pending) {
    // Beside the body is outside the view whenever the head looks ahead, and someone may have
    // come up there while the robot stood (Params::look_sides_rad): look right, then left,
    // standing (a turn meanwhile would move the sides). Only when an approach starts: contour
    // following and the general positioning it hands back to turn and creep all the time, and
    // standing to look there let the grid forget the obstacle they go round.
    struct Side {
      Timestamp looked;
      double heading_rad, pan_rad;
    };
    for (const Side& side :
         {Side{s().looked_right, s().looked_right_heading_rad, -p_.look_sides_rad},
          Side{s().looked_left, s().looked_left_heading_rad, p_.look_sides_rad}}) {
      // From before this phase began (a look while homing or aligning is no look after the stop),
      // too old, or the robot has turned since (that side is elsewhere now).
      if (side.looked.count() == 0 || side.looked < s().phase_since ||
          ToSeconds(now_ - side.looked) > p_.look_sides_max_age_s ||
          std::fabs(WrapAngle(in_.odom.pose.theta_rad - side.heading_rad)) >
              std::max(p_.look_before_start_rad, 0.1)) {
        look_pan_rad_ = side.pan_rad;
        return {};
      }
    }
  }
  if (p_.look_before_start_rad > 0 && starting) {
    // The grid only knows what the head looked at. Starting off along an arc it has not looked
    // along (after a turn in place the head points toward the turn) could drive into what came
    // up meanwhile: hold v until a frame looked there.
    const double pan =
        obstacle::DesiredPanRad(t.v_mps, t.w_radps, p_.pan_lookahead_s, p_.pan_max_rad);
    const double off = WrapAngle(in_.odom.pose.theta_rad + pan - g.view_heading_rad);
    if (std::fabs(off) > p_.look_before_start_rad) {
      look_pan_rad_ = pan;
      t.v_mps = 0;
      return t;
    }
  }
  if (starting) s().look_sides_pending = false;  // it has looked: it drives off
  const double d = ClearDistance(t);
  double scale =
      obstacle::SpeedScaleForClearance(d, p_.obstacle_stop_distance_m, p_.obstacle_slow_distance_m);
  if (p_.near_sector_half_angle_rad > 0 && s().phase == Phase::kGeneralPositioning) {
    // Near field (Params::near_sector_half_angle_rad): what stands just beside the corridor.
    const double near =
        obstacle::NearestInSector(g, in_.odom.pose, -p_.near_sector_half_angle_rad,
                                  p_.near_sector_half_angle_rad, p_.near_slow_range_m);
    scale = std::min(
        scale, obstacle::SpeedScaleForClearance(near, p_.near_stop_range_m, p_.near_slow_range_m));
  }
  if (scale <= 0) s().hold = Reason::kObstacleBlocked;
  t.v_mps *= scale;
  if (p_.side_limit_speed_mps > 0 && s().phase == Phase::kGeneralPositioning &&
      t.v_mps > p_.side_limit_speed_mps) {
    // Speed limit beside the robot (Params::side_limit_*): someone walking there may step in.
    // The hold is asked first: while it runs, Run()'s all-round query has already seen anyone in
    // the sector, so the sector need not be searched again.
    const bool recent =
        s().moving_near.count() != 0 && ToSeconds(now_ - s().moving_near) <= p_.side_limit_hold_s;
    if (recent || obstacle::NearestInSector(g, in_.odom.pose, -p_.side_limit_half_angle_rad,
                                            p_.side_limit_half_angle_rad, p_.side_limit_range_m,
                                            obstacle::CellKind::kMoving) < p_.side_limit_range_m) {
      t.v_mps = p_.side_limit_speed_mps;
      out_.side_limited = true;
    }
  }
  return t;
}

Twist Stepper::RunGeneralPositioning(const Target& t) {
  const Pose2 m = Map();
  const double dx = t.pose.x_m - m.x_m, dy = t.pose.y_m - m.y_m;
  const double dist = std::hypot(dx, dy);
  if (ArrivalSwitch(t, dist)) return {};
  if (!grid_fresh_) {
    s().hold = Reason::kObstacleGridStale;  // cannot see obstacles: do not drive blind
    return {};
  }
  s().phase_elapsed_s += dt_;
  if (PositioningStalled(t, dist)) return {};
  if (s().returning_to_leash) {
    if (LeashOffset(t) > p_.contour_leash_m) return ReturnToLeash(t);
    s().returning_to_leash = false;
  }
  const double bearing = WrapAngle(std::atan2(dy, dx) - m.theta_rad);
  Twist cmd;
  cmd.w_radps =
      std::clamp(p_.gp_heading_gain_per_s * bearing, -p_.max_turn_radps, p_.max_turn_radps);
  if (std::fabs(bearing) < p_.gp_turn_in_place_rad) {
    cmd.v_mps = std::min(p_.max_speed_mps, p_.gp_distance_gain_per_s * dist) * std::cos(bearing);
  }
  bool blocked = false;
  if (cmd.v_mps > 0) {
    const double ahead = ClearDistance(cmd);
    // Only an obstacle nearer than the target needs going round.
    blocked = ahead < p_.avoid_trigger_distance_m && ahead < dist;
    if (blocked) {
      // A gap the robot fits through (a doorway aimed at off-centre because of odometry drift,
      // a passage between furniture) needs no contour following, which would lead the robot
      // along the wall away from the gap: bend the arc a little if that frees the corridor up
      // to the trigger distance.
      const double w = obstacle::NearestFreeTurnRate(
          in_.obstacles, in_.odom.pose, cmd.v_mps, cmd.w_radps, cmd.w_radps - p_.gp_gap_steer_radps,
          cmd.w_radps + p_.gp_gap_steer_radps, p_.corridor_half_width_m(),
          std::min(dist, p_.avoid_trigger_distance_m));
      if (!std::isnan(w)) {
        cmd.w_radps = w;
        s().blocked_wait_s = 0;
        return ConstrainByGrid(cmd);
      }
      // What blocks is only on the arc that turns toward the target, not on the straight line
      // to it: turn on the spot to face the target and drive on then. Contour following leaves
      // the outline exactly when that line is clear (TargetDirectionClear); driving off at once
      // curved the robot back into the outline, and GENERAL_POSITIONING and OBSTACLE_AVOIDANCE
      // took turns every second for two minutes without the robot moving (apartment roam, seed
      // 5, target 21: beside the corridor's wall between nodes 8 and 7).
      if (TargetDirectionClear(t, dist)) {
        s().blocked_wait_s = 0;
        return Twist{0.0, TurnCommand(bearing, p_.gp_heading_gain_per_s, p_.align_min_turn_radps,
                                      p_.max_turn_radps)};
      }
      const bool recent = s().last_avoid_side != 0 &&
                          ToSeconds(now_ - s().last_avoid_end) < p_.contour_follow_timeout_s;
      // Stand and look first (Params::avoid_wait_s); back from going round it, go on round.
      if (!recent && s().blocked_wait_s < p_.avoid_wait_s) {
        s().blocked_wait_s += dt_;
        s().hold = Reason::kObstacleBlocked;
        return {};
      }
      // Where the leash allows no round (led off as far as any may go), a round would be given
      // up on its first step, every cycle: go back toward the line instead, the taught edge's
      // free floor (apartment roam, seed 3: standing 1 m off the edge, inside the bedroom beside
      // it, the robot waited 43 s for the approach's watchdog).
      const double offset = LeashOffset(t);
      if (offset > LeashLimit(offset)) {
        s().returning_to_leash = true;
        return ReturnToLeash(t);
      }
      const int side = recent ? s().last_avoid_side
                              : obstacle::ChooseAvoidanceSide(in_.obstacles, in_.odom.pose, bearing,
                                                              p_.corridor_half_width_m(),
                                                              p_.obstacle_lookahead_m);
      EnterPhase(Phase::kObstacleAvoidance);
      s().avoid_side = side;
      s().avoid_entry_offset_m = offset;
      return RunObstacleAvoidance(t);
    }
  }
  if (!blocked) s().blocked_wait_s = 0;
  return ConstrainByGrid(cmd);
}

bool Stepper::TargetDirectionClear(const Target& t, double distance_m) const {
  // Contour following leaves the obstacle once it no longer stands between the robot and the
  // target (as the Bug algorithms leave the boundary): a person who stepped aside, or the end of
  // a piece of furniture. Followed for the full contour_follow_timeout_s, the contour of a
  // person in a corridor led the robot along the wall and through the next door, metres from
  // the target (apartment roam).
  return ClearToward(t.pose.x_m, t.pose.y_m,
                     std::min(distance_m, p_.avoid_trigger_distance_m + p_.contour_leave_margin_m));
}

bool Stepper::ClearToward(double x_m, double y_m, double need_m) const {
  const Pose2 m = Map();
  Pose2 facing = in_.odom.pose;
  facing.theta_rad =
      WrapAngle(facing.theta_rad + std::atan2(y_m - m.y_m, x_m - m.x_m) - m.theta_rad);
  return obstacle::DistanceAlongArc(in_.obstacles, facing, p_.contour.speed_mps, 0.0,
                                    p_.corridor_half_width_m(), need_m) >= need_m;
}

Twist Stepper::ReturnToLeash(const Target& t) {
  // Toward the nearest point of the approach's segment, from where the approach began to the
  // target; where that way is blocked too (a wall of the room it was led into, someone in the
  // door), stand: whoever it is walks on, and a wall ends the approach by its no-progress
  // watchdog, which relocalizes.
  const Pose2 m = Map();
  const Point foot = NearestOnSegment(s().approach_from_x_m, s().approach_from_y_m, t.pose.x_m,
                                      t.pose.y_m, m.x_m, m.y_m);
  const double fx = foot.x_m - m.x_m, fy = foot.y_m - m.y_m;
  const double dist = std::hypot(fx, fy);
  const double bearing = WrapAngle(std::atan2(fy, fx) - m.theta_rad);
  if (!ClearToward(foot.x_m, foot.y_m, std::min(dist, p_.avoid_trigger_distance_m))) {
    s().hold = Reason::kObstacleBlocked;
    return {};
  }
  Twist cmd;
  cmd.w_radps =
      TurnCommand(bearing, p_.gp_heading_gain_per_s, p_.align_min_turn_radps, p_.max_turn_radps);
  if (std::fabs(bearing) < p_.gp_turn_in_place_rad)
    cmd.v_mps = std::min(p_.max_speed_mps, p_.gp_distance_gain_per_s * dist) * std::cos(bearing);
  return ConstrainByGrid(cmd);
}

double Stepper::LeashOffset(const Target& t) const {
  const Pose2 m = Map();
  const double ax = out_.state.approach_from_x_m, ay = out_.state.approach_from_y_m;
  const double lx = t.pose.x_m - ax, ly = t.pose.y_m - ay;
  const double len = std::hypot(lx, ly);
  if (len < 1e-6) return 0;
  return std::fabs(lx * (m.y_m - ay) - ly * (m.x_m - ax)) / len;
}

bool Stepper::OffTheLeash(const Target& t) const {
  // The leash keeps the robot near a taught edge, which ran along free floor. The first leg of
  // a route from a pose guess is no edge: it is a straight line from wherever the robot got lost
  // to the node nearest the guess, often through a wall. There the contour is the wall's, and
  // going round it to the door takes the bounded rounds keeping their side, as the Bug
  // algorithms do; the leash turned each round back at 0.7 m and the robot paced a metre of
  // the wall until the target timed out (apartment roam, seed 3, targets 22 and 23: lost in
  // the bedroom beside node 6, 1.3 m from it through the wall, the door 1.5 m away).
  // A round that began beyond the leash (the robot came back from the other way round and is
  // blocked there) may go on while it leads no farther off than where it began. Ending it at
  // once handed over to GENERAL_POSITIONING and back within the same cycle, every cycle, and
  // the robot stood still until the approach timed out (stereo closed loop, box at (2.2, 0.05),
  // 160 px stereo lens: 0.70 m off the line). But the allowance is never more than the slack
  // beyond the leash: measured from each round's own start it grew round by round, and four
  // rounds round a walker took the robot 1.2 m off a corridor's edge, through the door beside
  // it into the bedroom (the same seed-3 target 22).
  return LeashOffset(t) > LeashLimit(out_.state.avoid_entry_offset_m);
}

bool Stepper::ApproachOnTaughtEdge() const {
  // The leg runs from the node before it (the route's start for leg 0) to its target.
  const State& st = out_.state;
  if (st.leg_index < 0 || st.leg_index >= st.route.num_legs) return false;
  const Pose2& a = st.leg_index == 0 ? st.route.start_pose
                                     : st.route.legs[static_cast<size_t>(st.leg_index - 1)].target;
  const Pose2& b = st.route.legs[static_cast<size_t>(st.leg_index)].target;
  const Point foot =
      NearestOnSegment(a.x_m, a.y_m, b.x_m, b.y_m, st.approach_from_x_m, st.approach_from_y_m);
  return std::hypot(st.approach_from_x_m - foot.x_m, st.approach_from_y_m - foot.y_m) <=
         p_.contour_leash_m;
}

double Stepper::LeashLimit(double entry_offset_m) const {
  const State& st = out_.state;
  if (p_.contour_leash_m <= 0 || (st.on_recovery_route && st.leg_index == 0) ||
      !ApproachOnTaughtEdge())
    return std::numeric_limits<double>::infinity();
  return std::min(std::max(p_.contour_leash_m, entry_offset_m + p_.contour_leash_slack_m),
                  p_.contour_leash_m + p_.contour_leash_slack_m);
}

bool Stepper::PositioningStalled(const Target& t, double distance_m) {
  // Bounded in time, and bounded in progress: cycling between general positioning and contour
  // following in a corner (each hand-over used to restart the leg's timer) ends in the homing
  // failure path, which relocalizes and replans instead of standing there for good.
  s().approach_elapsed_s += dt_;
  if (distance_m < s().approach_best_m - p_.gp_progress_m) {
    s().approach_best_m = distance_m;
    s().approach_stalled_s = 0;
  } else {
    s().approach_stalled_s += dt_;
  }
  if (s().approach_elapsed_s > p_.gp_leg_timeout_s ||
      s().approach_stalled_s > p_.gp_no_progress_timeout_s) {
    HomingFailed(t, /*approach_stalled=*/true);
    return true;
  }
  return false;
}

Twist Stepper::RunObstacleAvoidance(const Target& t) {
  const Pose2 m = Map();
  const double dist = std::hypot(t.pose.x_m - m.x_m, t.pose.y_m - m.y_m);
  if (dist <= p_.gp_arrival_bound_m) {
    EnterPhase(Phase::kPoseStabilization);
    return {};
  }
  if (!grid_fresh_) {
    s().hold = Reason::kObstacleGridStale;
    return {};
  }
  s().avoid_elapsed_s += dt_;
  if (PositioningStalled(t, dist)) return {};
  if (OffTheLeash(t)) {
    const int side = s().avoid_side;
    EnterPhase(Phase::kGeneralPositioning);
    s().last_avoid_side = -side;  // the next round goes the other way
    return {};
  }
  if (s().avoid_elapsed_s >= p_.contour_follow_timeout_s ||
      (p_.contour_leave_when_clear && s().avoid_elapsed_s >= p_.contour_leave_min_s &&
       TargetDirectionClear(t, dist))) {
    EnterPhase(Phase::kGeneralPositioning);  // heading to the target again
    return {};
  }
  const Twist cmd =
      obstacle::ContourFollowCommand(in_.obstacles, in_.odom.pose, s().avoid_side, p_.contour);
  return ConstrainByGrid(BendAwayFromContour(cmd));
}

std::optional<double> Stepper::ViewHeading(const Target& t) const {
  const VisualInput& v = in_.visual;
  if (!v.rotation_valid || v.node != t.node) return std::nullopt;
  const double seen = WrapAngle(t.pose.theta_rad + double{v.rotation_rad});
  if (std::fabs(WrapAngle(seen - Map().theta_rad)) > p_.pin_heading_max_correction_rad)
    return std::nullopt;
  return seen;
}

Twist Stepper::BendAwayFromContour(Twist cmd) const {
  // The follower looks for a blocked front in a +-35 deg sector; a contour met at 40-60 deg (a
  // wall the robot heads into at the follow distance, the inside of a corner) is outside it, so
  // the follower says "straight on" while the body's sweep along that arc meets the contour, and
  // ConstrainByGrid only scales the speed down, cycle by cycle, to zero: the robot crept into the
  // stop distance and stood there until the approach's watchdog (seen in the kill -9 fault run
  // and the roam). Instead bend the arc away from the followed side, the least that frees the
  // sweep for the follower's slow-down distance, and turn on the spot if no arc does.
  if (cmd.v_mps <= 0 || ClearDistance(cmd) >= p_.contour.front_slow_m) return cmd;
  const double away = out_.state.avoid_side >= 0 ? -1.0 : 1.0;
  constexpr double kStepRadps = 0.1;
  const double w_limit = away * p_.contour.max_turn_radps;
  for (double w = cmd.w_radps + away * kStepRadps; away * (w - w_limit) <= 1e-9;
       w += away * kStepRadps) {
    Twist bent{cmd.v_mps, w};
    if (ClearDistance(bent) >= p_.contour.front_slow_m) return bent;
  }
  return Twist{0.0, w_limit};
}

Twist Stepper::RunPoseStabilization(const Target& t) {
  const VisualInput& v = in_.visual;
  const bool fresh = Fresh(v.valid, v.stamp, now_, p_.camera_timeout_s) && v.node == t.node;
  s().phase_elapsed_s += dt_;
  if (s().phase_elapsed_s > p_.homing_timeout_s) {
    HomingFailed(t);
    return {};
  }
  const bool weak = !fresh || v.positive_matches < p_.homing_min_matches;
  if (weak && !s().weak_arrival) {
    s().hold = fresh ? Reason::kTooFewMatches : Reason::kCameraStale;
    s().lost_s += dt_;
    s().certified_frames = 0;
    if (fresh && v.stamp != s().last_homing_frame) {
      s().last_homing_frame = v.stamp;
      if (p_.homing_weak_view_min_matches > 0 &&
          v.positive_matches >= p_.homing_weak_view_min_matches) {
        PushHomingFrame(s(), v, in_.odom.pose.theta_rad);
        ++s().weak_frames;
      } else {
        s().weak_frames = 0;
      }
    }
    if (s().lost_s > p_.homing_fail_timeout_s) {
      if (!WeakViewArrival(t)) {
        HomingFailed(t);
        return {};
      }
      Log(Event::kWeakViewArrival, Reason::kNone, t.node);
      s().weak_arrival = true;
      if (!t.has_heading) {
        LegDone(t, /*pin=*/false);
        return {};
      }
      s().final_align = true;
      s().hold_cycles = 0;
    }
    return {};
  }
  if (!weak) {
    s().lost_s = 0;
    // The weak view's frames were kept for WeakViewArrival; settling averages the good ones.
    if (s().weak_frames > 0) s().recent_error_count = 0;
    s().weak_frames = 0;
  }

  if (s().final_align) {
    // The view's rotation is the measure, unless it disagrees with the map heading by more than
    // a pin may correct (see LegDone): then the map heading is the likelier one. After an
    // arrival on a weak view, odometry's heading is.
    const std::optional<double> seen = s().weak_arrival ? std::nullopt : ViewHeading(t);
    const double err = WrapAngle(t.pose.theta_rad - seen.value_or(Map().theta_rad));
    if (std::fabs(err) <= p_.final_heading_tolerance_rad) {
      if (++s().hold_cycles >= p_.final_align_hold_cycles) LegDone(t, !s().weak_arrival);
      return {};
    }
    s().hold_cycles = 0;
    return {
        0, TurnCommand(err, p_.final_align_gain_per_s, p_.align_min_turn_radps, p_.max_turn_radps)};
  }

  // Hysteresis: settle below the enter threshold, unsettle only above the exit threshold, so
  // noise around one threshold cannot make the robot start and stop. Both on the mean of the
  // last frames (Params::homing_done_average_frames): one frame's error is too noisy to latch.
  const double enter = t.pass_through ? p_.waypoint_done_enter_error : p_.homing_done_enter_error;
  const double exit = t.pass_through ? p_.waypoint_done_exit_error : p_.homing_done_exit_error;
  const bool new_frame = v.stamp != s().last_homing_frame;
  s().last_homing_frame = v.stamp;
  if (new_frame) PushHomingFrame(s(), v, in_.odom.pose.theta_rad);
  const int averaged = std::min(s().recent_error_count, p_.homing_done_average_frames);
  const double err = averaged > 0
                         ? ErrorOfNewestFrames(s(), averaged, p_.homing_done_average_vectors)
                         : double{v.homing_error};
  const bool enough_frames = s().recent_error_count >= p_.homing_done_average_frames;
  // A weak view steers but does not certify arrival at a stop (Params::homing_done_min_matches).
  // A node the route passes only re-anchors odometry: its homing is not held up by this.
  const bool certifiable = t.pass_through || v.positive_matches >= DoneMinMatches(v);
  if (new_frame) s().certified_frames = certifiable ? s().certified_frames + 1 : 0;
  bool below = enough_frames && err <= enter;
  if (below && !s().settled && !t.pass_through && p_.homing_done_refine_error > 0 &&
      err > p_.homing_done_refine_error) {
    // Home on a little nearer first (Params::homing_done_refine_error), for a bounded time.
    s().refine_s += dt_;
    below = s().refine_s >= p_.homing_done_refine_s;
  }
  // The plateau (Params::homing_plateau_after_s): settled on many frames' mean, and held at once,
  // since its own window already is the evidence the hold would gather.
  const bool plateau = !s().settled && OnPlateau(t, v);
  if (plateau) {
    Log(Event::kHomingPlateau, Reason::kNone, t.node);
    s().converged_cycles = p_.homing_done_hold_cycles - 1;
    s().converged_frames = p_.homing_done_hold_frames - (new_frame ? 1 : 0);
  }
  if ((below && certifiable) || plateau) {
    s().settled = true;
  } else if (err > exit || !certifiable) {
    s().settled = false;
    s().converged_cycles = 0;
    s().converged_frames = 0;
  }
  if (s().settled) {
    if (new_frame) ++s().converged_frames;
    if (++s().converged_cycles >= p_.homing_done_hold_cycles &&
        s().converged_frames >= p_.homing_done_hold_frames) {
      if (SettledOffOdometry(t)) {
        Log(Event::kHomingDisagreesWithOdometry, Reason::kNone, t.node);
        if (s().homing_refused_node == t.node) {
          HomingFailed(t);
        } else {
          s().homing_refused_node = t.node;
          EnterPhase(Phase::kGeneralPositioning);
        }
        return {};
      }
      if (t.has_heading) {
        s().final_align = true;
        s().hold_cycles = 0;
      } else {
        LegDone(t);
      }
    }
    return {};
  }
  const Twist cmd =
      Eq4Command(v.home_vx, v.home_vy, p_.eq4_k_alpha, p_.eq4_K_alpha_per_s, p_.homing_speed_gain,
                 p_.homing_min_speed_mps, p_.homing_max_speed_mps, p_.max_turn_radps);
  // Homing is driven by the camera, but it must not run into someone who stepped in the way:
  // the grid still limits the speed when it is fresh (homing does not wait for it otherwise).
  if (!grid_fresh_) return cmd;
  const Twist held = ConstrainByGrid(cmd);
  if (cmd.v_mps > 0 && held.v_mps <= 0) {
    s().held_s += dt_;
    if (s().held_s > p_.homing_held_timeout_s) {
      HomingFailed(t);
      return {};
    }
  }
  return held;
}

void Stepper::Finish(Twist cmd, const State& prev) {
  // Fail-safe gates: never move while stopped, faulted, without odometry or healthy drives.
  const bool moving = cmd.v_mps != 0 || cmd.w_radps != 0;
  if (s().mode == Mode::kStopped && !s().drive_active) cmd = {};
  if (s().mode == Mode::kFault) cmd = {};
  if (moving && !odom_fresh_) {
    cmd = {};
    s().hold = Reason::kOdometryStale;
  } else if (moving && !motor_ok_) {
    cmd = {};
    s().hold = motor_hold_;
  }
  if (!std::isfinite(cmd.v_mps) || !std::isfinite(cmd.w_radps)) cmd = {};
  cmd.v_mps = std::clamp(cmd.v_mps, -p_.max_speed_mps, p_.max_speed_mps);
  cmd.w_radps = std::clamp(cmd.w_radps, -p_.max_turn_radps, p_.max_turn_radps);

  // Acceleration limit on speeding up only; slowing down and stopping act at once.
  auto limit = [this](double target, double last, double rate) {
    const bool slowing =
        (target == 0) || (target * last > 0 && std::fabs(target) <= std::fabs(last));
    if (slowing) return target;
    return std::clamp(target, last - rate * dt_, last + rate * dt_);
  };
  out_.wheels.v_mps = limit(cmd.v_mps, s().last_command.v_mps, p_.max_accel_mps2);
  out_.wheels.w_radps = limit(cmd.w_radps, s().last_command.w_radps, p_.max_turn_accel_radps2);
  s().last_command = out_.wheels;
  if (look_pan_rad_) {
    out_.pan_target_rad = *look_pan_rad_;
  } else {
    double pan =
        obstacle::DesiredPanRad(cmd.v_mps, cmd.w_radps, p_.pan_lookahead_s, p_.pan_max_rad);
    if (p_.pan_sweep_rad > 0 && cmd.v_mps >= p_.pan_sweep_min_speed_mps) {
      // Look to the sides as well while driving fast (Params::pan_sweep_rad). A function of
      // the time, so the machine stays pure.
      const double phase =
          2.0 * M_PI * std::fmod(ToSeconds(now_), p_.pan_sweep_period_s) / p_.pan_sweep_period_s;
      pan = std::clamp(pan + p_.pan_sweep_rad * std::sin(phase), -p_.pan_max_rad, p_.pan_max_rad);
    }
    out_.pan_target_rad = pan;
  }

  const bool targeting =
      s().mode == Mode::kNavigating && s().phase != Phase::kPlanning && s().phase != Phase::kNone;
  s().vision_target_node = targeting ? CurrentTarget(s()).node : kNoNode;
  s().obstacles_wanted = targeting;
  s().vision_wanted = false;
  if (targeting) {
    const Target t = CurrentTarget(s());
    const Pose2 m = Map();
    const double dist = std::hypot(t.pose.x_m - m.x_m, t.pose.y_m - m.y_m);
    s().vision_wanted =
        s().phase == Phase::kPoseStabilization ||
        ((s().phase == Phase::kGeneralPositioning || s().phase == Phase::kObstacleAvoidance) &&
         dist <= std::max(p_.gp_match_switch_max_distance_m, p_.gp_arrival_bound_m));
  }

  if (s().mode != prev.mode) {
    Log(Event::kModeChanged, s().reason);
  } else if (s().phase != prev.phase) {
    Log(Event::kPhaseChanged, s().reason);
  }
  if (s().hold != prev.hold) Log(Event::kHoldChanged, s().hold);
}

}  // namespace

Pose2 MapPose(const State& state, const Pose2& odom_pose) {
  return Compose(state.map_from_odom, odom_pose);
}

StepOutput Step(const State& state, const Inputs& inputs, Timestamp now, const Params& params) {
  return Stepper(state, inputs, now, params).Run();
}

}  // namespace omninav::sm
