#include "daemon/runtime/control_loop.h"

#include <algorithm>
#include <cmath>

#include "drivers/base/log.h"

namespace omninav {
namespace {
constexpr const char* kLog = "control";
using protocol::Command;
using protocol::ErrorCode;
}  // namespace

ControlLoop::ControlLoop(Clock& clock, Options options, Hooks hooks, CommandQueue& commands,
                         ReplyQueue& replies)
    : clock_(clock),
      options_(options),
      hooks_(std::move(hooks)),
      commands_(commands),
      replies_(replies),
      lateness_(std::max<size_t>(options.timing_samples, 1)),
      period_(std::max<size_t>(options.timing_samples, 1)) {
  CopyText(state_.state, "READY");
  state_.current_node = -1;
  state_.goal_node = -1;
  state_.matches = -1;
  state_.score = -1;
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
    // Timing statistics (real time only means something for the monotonic clock).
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

    ControlCommand c;
    while (commands_.try_dequeue(c)) HandleCommand(c, now);
    Step(now);
    Publish(now);
    if (replies_pending_ && hooks_.wake_server) {
      hooks_.wake_server();
      replies_pending_ = false;
    }
  }
  // Fail-safe on the way out: zero motion.
  WheelCommand stop{};
  stop.stamp = clock_.now();
  stop.cycle = cycles_.load(std::memory_order_relaxed);
  wheel_.write(stop);
  CopyText(state_.state, "STOPPED");
  state_.substate[0] = '\0';
  state_.v_mps = state_.w_radps = 0;
  snapshot_.write(state_);
  OMNI_INFO(kLog, "control loop stopped after %llu cycles (%llu overruns)",
            static_cast<unsigned long long>(cycles_.load()),
            static_cast<unsigned long long>(state_.overruns));
}

void ControlLoop::Reply(const ControlCommand& c, bool ok, ErrorCode code, const char* message,
                        int64_t node) {
  ControlReply r;
  r.token = c.token;
  r.ok = ok;
  r.code = code;
  CopyText(r.message, message);
  r.node_id = node;
  // The reply queue is sized like the command queue, so it cannot be full while the command
  // was accepted; if it ever is, the server times the request out rather than this thread
  // allocating.
  if (!replies_.try_enqueue(r)) {
    static LogCounter lost;
    if (lost.first()) OMNI_ERR(kLog, "reply queue full; a client will time out");
  }
  replies_pending_ = true;
}

void ControlLoop::HandleCommand(const ControlCommand& c, Timestamp now) {
  // Any command ends teleoperation (fail-safe: the robot never keeps driving on a stale order).
  const bool was_driving = drive_until_ > now;
  drive_until_ = Timestamp{0};
  drive_v_ = drive_w_ = 0;
  switch (c.command) {
    case Command::kStop:
      CopyText(state_.state, "READY");
      state_.substate[0] = '\0';
      if (state_.goal_outcome[0] && std::string_view(state_.goal_outcome) == "active")
        CopyText(state_.goal_outcome, "cancelled");
      Reply(c, true, ErrorCode::kInternal,
            was_driving ? "stopped (teleoperation ended)" : "stopped");
      return;
    case Command::kDrive: {
      const std::string_view st(state_.state);
      if (st != "READY" && st != "MAPPING") {
        Reply(c, false, ErrorCode::kNotAllowed, "drive is for teleoperation in READY or MAPPING");
        return;
      }
      if (std::fabs(c.v_mps) > options_.max_speed_mps ||
          std::fabs(c.w_radps) > options_.max_turn_rate_radps) {
        Reply(c, false, ErrorCode::kBadArgument,
              "above the configured [nav] max_speed_mps / max_turn_rate_radps");
        return;
      }
      drive_v_ = c.v_mps;
      drive_w_ = c.w_radps;
      drive_until_ = now + FromSeconds(c.duration_s);
      Reply(c, true, ErrorCode::kInternal, "driving");
      return;
    }
    default:
      Reply(c, false, ErrorCode::kUnavailable,
            "this omninavd has no navigation module for that command yet");
      return;
  }
}

void ControlLoop::Step(Timestamp now) {
  if (drive_until_ > now) {
    state_.v_mps = drive_v_;
    state_.w_radps = drive_w_;
  } else {
    state_.v_mps = state_.w_radps = 0;
  }
  if (auto odo = odometry_.read()) {
    state_.x_m = odo->x_m;
    state_.y_m = odo->y_m;
    state_.theta_rad = odo->theta_rad;
    state_.pose_valid = true;
  }
}

void ControlLoop::Publish(Timestamp now) {
  const uint64_t cycle = cycles_.load(std::memory_order_relaxed) + 1;
  WheelCommand w{};
  w.v_mps = state_.v_mps;
  w.w_radps = state_.w_radps;
  w.stamp = now;
  w.cycle = cycle;
  wheel_.write(w);
  state_.cycle = cycle;
  state_.stamp = now;
  snapshot_.write(state_);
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
