#include "daemon/runtime/control_loop.h"

#include <algorithm>
#include <cerrno>
#include <cmath>

#include "drivers/base/log.h"

namespace omninav {
namespace {
constexpr const char* kLog = "control";
using protocol::Command;
using protocol::ErrorCode;

double WrapAngle(double a) {
  return std::remainder(a, 2.0 * 3.14159265358979323846);
}
// What the client hears when a node could not be stored (the log has the details).
const char* NodeStoreFailure(int32_t error) {
  switch (error) {
    case ENODATA:
      return "not stored: the view has too few features to be a node (dark, bare or blocked "
             "place; move a little and add it again)";
    case EEXIST:
      return "not stored: a node with that name already exists";
    case EROFS:
    case EACCES:
    case EPERM:
      return "not stored: the map file is read-only (the map is unchanged)";
    case ENOSPC:
      return "not stored: the disk is full (the map is unchanged)";
    default:
      return "the node could not be stored (see omninavd's log: camera or map file)";
  }
}

}  // namespace

ControlLoop::ControlLoop(Clock& clock, Options options, Hooks hooks, CommandQueue& commands,
                         ReplyQueue& replies, MotionBackend* motion, Perception* perception)
    : clock_(clock),
      options_(options),
      hooks_(std::move(hooks)),
      commands_(commands),
      replies_(replies),
      motion_(motion),
      perception_(perception),
      lateness_(std::max<size_t>(options.timing_samples, 1)),
      period_(std::max<size_t>(options.timing_samples, 1)) {
  CopyText(state_.state, "READY");
  state_.current_node = -1;
  state_.goal_node = -1;
  state_.matches = -1;
  state_.score = -1;
  state_.scored_node = -1;
}

void ControlLoop::Run() {
  const Duration period = FromSeconds(1.0 / options_.rate_hz);
  SimClock* sim = options_.simulation ? dynamic_cast<SimClock*>(&clock_) : nullptr;
  MonotonicClock wall;
  const Timestamp wall_start = wall.now();
  const Timestamp sim_start = clock_.now();
  Timestamp deadline = clock_.now();
  Timestamp last_wake = wall.now();
  OMNI_INFO(kLog, "control loop at %.1f Hz (%s)", options_.rate_hz,
            sim ? "simulated clock, this thread steps it" : "monotonic clock");

  while (!stop_.load(std::memory_order_acquire)) {
    deadline += period;
    if (sim) {
      // The stepper: the simulated drives, bus and plant advance to the cycle's time, and the
      // clock with them (every other simulated thread sleeps on this clock).
      if (motion_) motion_->Advance(deadline);
      sim->advance_to(deadline);
      if (options_.speed_up > 0) {
        const auto sim_elapsed = deadline - sim_start;
        const Timestamp wall_deadline =
            wall_start + Duration(static_cast<int64_t>(static_cast<double>(sim_elapsed.count()) /
                                                       options_.speed_up));
        wall.sleep_until(wall_deadline);
      }
      if (hooks_.before_step) hooks_.before_step(deadline);
    } else {
      if (!clock_.sleep_until(deadline)) break;
    }
    const Timestamp now = clock_.now();
    const Timestamp wake = wall.now();
    const Duration late = sim ? Duration(0) : now - deadline;
    lateness_[timing_count_ % lateness_.size()] =
        static_cast<float>(std::chrono::duration<double, std::micro>(late).count());
    period_[timing_count_ % period_.size()] =
        static_cast<float>(std::chrono::duration<double, std::micro>(wake - last_wake).count());
    ++timing_count_;
    state_.last_period_ms = ToMillis(wake - last_wake);
    last_wake = wake;
    if (late > period) {
      // Overrun by more than a whole period: count it and re-anchor instead of bursting cycles.
      ++state_.overruns;
      state_.max_overrun_ms = std::max(state_.max_overrun_ms, ToMillis(late));
      deadline = now;
    }

    Step(now);
    Publish(now);
    if (replies_pending_ && hooks_.wake_server) {
      hooks_.wake_server();
      replies_pending_ = false;
    }
  }
  // Fail-safe on the way out: zero motion, then the drives are quick-stopped and disabled.
  const Timestamp end = clock_.now();
  if (motion_) {
    motion_->Command(0, 0, end);
    motion_->Shutdown(end);
  }
  WheelCommand stop{};
  stop.stamp = end;
  stop.cycle = cycles_.load(std::memory_order_relaxed);
  wheel_.write(stop);
  CopyText(state_.state, "STOPPED");
  state_.substate[0] = '\0';
  state_.v_mps = state_.w_radps = 0;
  snapshot_.write(state_);
  // Replies still owed (node_add waiting for storage) are answered so no client hangs.
  for (auto& d : deferred_)
    if (d.request_id) Reply(d.token, false, ErrorCode::kShuttingDown, "omninavd is stopping");
  if (replies_pending_ && hooks_.wake_server) hooks_.wake_server();
  OMNI_INFO(kLog, "control loop stopped after %llu cycles (%llu overruns)",
            static_cast<unsigned long long>(cycles_.load()),
            static_cast<unsigned long long>(state_.overruns));
}

void ControlLoop::Reply(uint64_t token, bool ok, ErrorCode code, const char* message,
                        int64_t node) {
  ControlReply r;
  r.token = token;
  r.ok = ok;
  r.code = code;
  CopyText(r.message, message);
  r.node_id = node;
  r.goal_seq = state_.goal_seq;
  // The reply queue is sized like the command queue, so it cannot be full while the command
  // was accepted; if it ever is, the client times out rather than this thread allocating.
  if (!replies_.try_enqueue(r)) {
    static LogCounter lost;
    if (lost.first()) OMNI_ERR(kLog, "reply queue full; a client will time out");
  }
  replies_pending_ = true;
}

sm::Command ControlLoop::NextCommand(ControlCommand* taken) {
  sm::Command c;
  taken->token = 0;
  if (!commands_.try_dequeue(*taken)) return c;
  c.id = static_cast<uint32_t>(taken->token);
  switch (taken->command) {
    case Command::kStop:
      c.kind = sm::CommandKind::kStop;
      break;
    case Command::kMapStart:
      c.kind = sm::CommandKind::kStartMapping;
      if (taken->node_id >= 0) {
        c.from_existing = true;
        c.node = static_cast<uint32_t>(taken->node_id);
        c.node_pose.x_m = taken->node_x_m;
        c.node_pose.y_m = taken->node_y_m;
        c.node_pose.theta_rad = taken->node_theta_rad;
      }
      break;
    case Command::kNodeAdd:
      c.kind = sm::CommandKind::kAddNode;
      CopyText(c.name, taken->name);
      break;
    case Command::kMapStop:
      c.kind = sm::CommandKind::kStopMapping;
      break;
    case Command::kLocalize:
      c.kind = sm::CommandKind::kLocalize;
      break;
    case Command::kGoto:
      c.kind = sm::CommandKind::kGoto;
      c.node = static_cast<uint32_t>(taken->node_id);
      break;
    case Command::kDrive:
      if (std::fabs(taken->v_mps) > options_.params.max_speed_mps ||
          std::fabs(taken->w_radps) > options_.params.max_turn_radps) {
        Reply(taken->token, false, ErrorCode::kBadArgument,
              "above the configured [nav] max_speed_mps / max_turn_rate_radps");
        taken->token = 0;
        return sm::Command{};
      }
      c.kind = sm::CommandKind::kDrive;
      c.drive_v_mps = taken->v_mps;
      c.drive_w_radps = taken->w_radps;
      c.drive_duration_s = taken->duration_s;
      break;
    default:
      Reply(taken->token, false, ErrorCode::kInternal, "not a control command");
      taken->token = 0;
      return sm::Command{};
  }
  return c;
}

void ControlLoop::ReadPerception(sm::Inputs& in) {
  if (!perception_) return;
  Perception& p = *perception_;
  if (auto v = p.visual.read()) in.visual = *v;
  if (auto o = p.obstacles.read()) in.obstacles = *o;
  if (auto l = p.localization.read();
      l && l->request_id != 0 && l->request_id == sm_.pending_localize_request)
    in.localization = *l;
  if (auto vs = p.vision_status.read()) {
    state_.matches = vs->matches;
    if (vs->scored_node != sm::kNoNode) {
      state_.score = vs->score;
      state_.scored_node = vs->scored_node;
      state_.score_ok = vs->score_ok;
    }
  }
}

void ControlLoop::Dispatch(const sm::Effect& e) {
  if (!perception_) {
    // Without the perception threads the answer is an honest failure: the state machine leaves
    // the waiting state through its timeouts and the client hears why.
    static LogCounter unwired;
    if (unwired.first())
      OMNI_WARN(kLog, "no vision/storage threads: map storage, localization and planning fail");
    return;
  }
  Perception& p = *perception_;
  bool queued = true;
  switch (e.kind) {
    case sm::EffectKind::kStoreNode:
    case sm::EffectKind::kLocalize:
      queued = p.to_vision.try_enqueue(e);  // answered with the next camera frame
      break;
    case sm::EffectKind::kPlanRoute:
      p.Started();
      queued = p.to_storage.try_enqueue(e);
      if (!queued) p.Finished();
      p.storage_wake.Notify();
      break;
    case sm::EffectKind::kLogEvent:
      break;
  }
  if (!queued) {
    static LogCounter full;
    if (full.first()) OMNI_ERR(kLog, "a perception queue is full; the request times out");
  }
}

void ControlLoop::AnswerDeferred(const sm::Command& a) {
  if (a.kind != sm::CommandKind::kNodeStored) return;
  for (Deferred& d : deferred_) {
    if (d.request_id == 0 || d.request_id != a.request_id) continue;
    char msg[96];
    if (a.ok) {
      std::snprintf(msg, sizeof(msg), "node %u stored", a.node);
      Reply(d.token, true, ErrorCode::kInternal, msg, a.node);
    } else {
      Reply(d.token, false, a.error == EEXIST ? ErrorCode::kBadArgument : ErrorCode::kUnavailable,
            NodeStoreFailure(a.error));
    }
    d = Deferred{};
  }
}

void ControlLoop::Step(Timestamp now) {
  sm::Inputs in{};
  if (motion_) {
    in.odom = motion_->odometry();
    in.motor = motion_->motor();
  }
  ReadPerception(in);
  ControlCommand taken;
  taken.token = 0;
  sm::Command answer;
  if (perception_ && perception_->answers.try_dequeue(answer)) {
    in.command = answer;
    AnswerDeferred(answer);
  } else {
    in.command = NextCommand(&taken);
  }
  const sm::StepOutput out = sm::Step(sm_, in, now, options_.params);
  sm_ = out.state;
  pan_rad_ = out.pan_target_rad;
  if (motion_) {
    motion_->CommandPan(pan_rad_, now);
    motion_->Command(out.wheels.v_mps, out.wheels.w_radps, now);
  }
  state_.v_mps = out.wheels.v_mps;
  state_.w_radps = out.wheels.w_radps;
  if (in.odom.valid) last_odom_ = in.odom;
  for (const sm::Effect& e : out.effects) Dispatch(e);
  HandleEffects(out, taken.token ? &taken : nullptr, now);
}

void ControlLoop::HandleEffects(const sm::StepOutput& out, const ControlCommand* taken,
                                Timestamp now) {
  (void)now;
  bool rejected = false;
  sm::Reason reject_reason = sm::Reason::kNone;
  uint32_t store_request = 0;
  for (const sm::Effect& e : out.effects) {
    switch (e.event) {
      case sm::Event::kCommandRejected:
        if (taken && e.command_id == static_cast<uint32_t>(taken->token)) {
          rejected = true;
          reject_reason = e.reason;
        }
        break;
      case sm::Event::kGoalReached:
        CopyText(state_.goal_outcome, "reached");
        break;
      case sm::Event::kHomingFailed:
        OMNI_NOTICE(kLog, "homing to node %u failed: relocalize and replan", e.node);
        break;
      case sm::Event::kHomingDisagreesWithOdometry:
        OMNI_NOTICE(kLog,
                    "homing settled off node %u by odometry (a false equilibrium): approaching "
                    "it on odometry, then homing again",
                    e.node);
        break;
      case sm::Event::kWeakViewArrival:
        OMNI_NOTICE(kLog,
                    "node %u reached on a weak view (few matches), confirmed by odometry; the "
                    "map pose is kept from odometry",
                    e.node);
        break;
      case sm::Event::kHomingPlateau:
        OMNI_NOTICE(kLog,
                    "node %u settled on the mean of many frames: one frame's error there stays "
                    "above the settling threshold (a noisy view)",
                    e.node);
        break;
      case sm::Event::kFaultResumed:
        OMNI_NOTICE(kLog, "fault reset: resuming the leg to node %u on odometry", e.node);
        break;
      case sm::Event::kLocalizationDisputed:
        OMNI_NOTICE(kLog,
                    "localization named node %u, far from where odometry puts the robot: homing "
                    "to it to localize again there",
                    e.node);
        break;
      case sm::Event::kConfirmByHoming:
        OMNI_NOTICE(kLog,
                    "localization ambiguous between neighbours %u and %u: homing to %u to "
                    "localize again there",
                    e.node, e.other_node, e.node);
        break;
      case sm::Event::kNodeStoreFailed:
        // The store timed out or failed: whoever waits for it hears so.
        for (Deferred& d : deferred_) {
          if (d.request_id == 0 || d.request_id == sm_.pending_store_request) continue;
          Reply(d.token, false, ErrorCode::kUnavailable, "the node could not be stored in time");
          d = Deferred{};
        }
        break;
      case sm::Event::kModeChanged:
        OMNI_INFO(kLog, "mode %s%s%s (%s)", sm::ModeName(e.mode),
                  e.phase != sm::Phase::kNone ? "/" : "", sm::PhaseName(e.phase),
                  sm::ReasonName(e.reason));
        break;
      case sm::Event::kPhaseChanged:
        OMNI_INFO(kLog, "phase %s", sm::PhaseName(e.phase));
        break;
      default:
        break;
    }
    if (e.kind == sm::EffectKind::kStoreNode) store_request = e.request_id;
  }
  if (!taken) return;
  if (rejected) {
    char msg[128];
    std::snprintf(msg, sizeof(msg), "%s refused in %s%s%s (%s)",
                  protocol::CommandName(taken->command), sm::ModeName(out.state.mode),
                  out.state.phase != sm::Phase::kNone ? "/" : "", sm::PhaseName(out.state.phase),
                  sm::ReasonName(reject_reason));
    Reply(taken->token, false, ErrorCode::kNotAllowed, msg);
    return;
  }
  if (store_request != 0) {
    // map_start / node_add: the reply waits for the storage thread's answer (the node's id).
    for (Deferred& d : deferred_) {
      if (d.request_id != 0) continue;
      d = Deferred{store_request, taken->token};
      return;
    }
  }
  if (taken->command == Command::kGoto) {
    ++state_.goal_seq;
    CopyText(state_.goal_outcome, "active");
    state_.goal_node = taken->node_id;
  }
  if (taken->command == Command::kStop && std::string_view(state_.goal_outcome) == "active")
    CopyText(state_.goal_outcome, "cancelled");
  char msg[96];
  std::snprintf(msg, sizeof(msg), "%s: %s%s%s", protocol::CommandName(taken->command),
                sm::ModeName(out.state.mode), out.state.phase != sm::Phase::kNone ? "/" : "",
                sm::PhaseName(out.state.phase));
  Reply(taken->token, true, ErrorCode::kInternal, msg,
        taken->command == Command::kGoto ? taken->node_id : -1);
}

void ControlLoop::Publish(Timestamp now) {
  const uint64_t cycle = cycles_.load(std::memory_order_relaxed) + 1;
  WheelCommand w{};
  w.v_mps = state_.v_mps;
  w.w_radps = state_.w_radps;
  w.stamp = now;
  w.cycle = cycle;
  wheel_.write(w);

  CopyText(state_.state, sm::ModeName(sm_.mode));
  CopyText(state_.substate, sm::PhaseName(sm_.phase));
  if (last_odom_.valid) {
    const sm::Pose2 p = sm_.map_pose_known ? sm::MapPose(sm_, last_odom_.pose) : last_odom_.pose;
    state_.x_m = p.x_m;
    state_.y_m = p.y_m;
    state_.theta_rad = WrapAngle(p.theta_rad);
    state_.pose_valid = true;
  }
  state_.current_node = sm_.current_node == sm::kNoNode ? -1 : int64_t{sm_.current_node};
  if (sm_.has_goal) state_.goal_node = sm_.goal_node;
  if (std::string_view(state_.goal_outcome) == "active" && sm_.mode != sm::Mode::kNavigating &&
      sm_.mode != sm::Mode::kLocalizing)
    CopyText(state_.goal_outcome, sm_.reason == sm::Reason::kGoalReached ? "reached" : "failed");
  state_.route_edges_left =
      sm_.mode == sm::Mode::kNavigating ? std::max(0, int{sm_.route.num_legs} - sm_.leg_index) : 0;
  state_.progress =
      sm_.route.num_legs
          ? std::clamp(static_cast<double>(sm_.leg_index) / sm_.route.num_legs, 0.0, 1.0)
          : 0.0;
  const sm::Reason why = sm_.hold != sm::Reason::kNone ? sm_.hold : sm_.reason;
  CopyText(state_.fault, sm::ReasonName(why));
  if (motion_) {
    const TruthSample t = motion_->truth();
    state_.truth_valid = t.valid;
    state_.truth_x_m = t.x_m;
    state_.truth_y_m = t.y_m;
    state_.truth_theta_rad = WrapAngle(t.theta_rad);
    state_.collisions = t.collisions;
  }
  state_.cycle = cycle;
  state_.stamp = now;
  snapshot_.write(state_);
  if (perception_) {
    ControlView v{};
    v.stamp = now;
    v.cycle = cycle;
    v.vision_target_node = sm_.vision_target_node;
    v.mapping = sm_.mode == sm::Mode::kMapping;
    v.odom = last_odom_.pose;
    v.odom_valid = last_odom_.valid;
    v.pan_rad = pan_rad_;
    perception_->view.write(v);
  }
  cycles_.store(cycle, std::memory_order_release);
}

std::vector<float> ControlLoop::lateness_us() const {
  const size_t n = std::min(timing_count_, lateness_.size());
  return std::vector<float>(lateness_.begin(), lateness_.begin() + static_cast<long>(n));
}

std::vector<float> ControlLoop::period_us() const {
  const size_t n = std::min(timing_count_, period_.size());
  // The first sample is the gap before the first cycle, not a period.
  if (n <= 1) return {};
  return std::vector<float>(period_.begin() + 1, period_.begin() + static_cast<long>(n));
}

}  // namespace omninav
