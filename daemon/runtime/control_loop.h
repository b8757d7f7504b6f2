// ControlLoop: omninavd's control thread. A fixed-rate loop on absolute deadlines that drains the
// command queue, reads the latest inputs, steps the navigation logic, and publishes the wheel
// command and a StateSnapshot.
//
// Nothing on the cycle allocates, locks or throws: commands and replies travel through
// pre-allocated SPSC queues (try_enqueue never allocates), inputs and outputs through Latest<T>,
// and the timing statistics go into a ring allocated at construction.
//
// Timing. Real: deadline += period, Clock::sleep_until(deadline) (clock_nanosleep TIMER_ABSTIME),
// so the loop never drifts; an overrun is counted and the next deadline is re-anchored rather than
// bursting to catch up. Simulation: the control thread is the *stepper*: each cycle it advances
// the SimClock to the cycle's deadline (every other simulated thread sleeps on that clock), then,
// if speed_up > 0, paces itself against the wall clock at speed_up simulated seconds per second.
// A lockstep hook lets the simulation make the cycle wait for results computed at its time (the
// vision result of the frame rendered at t), so a run depends on the seed, not on machine load.
//
// Motion is fail-safe here: teleoperation ends after its duration or on any other command, a
// stop command or shutdown publishes a zero command, and the wheel command carries its stamp so
// the CAN thread zeroes it when it goes stale.
//
// Thread-safety: Run() on the control thread only; RequestStop(), snapshot(), cycles() and the
// queues' producer/consumer ends as documented on each member.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "daemon/runtime/mailboxes.h"
#include "daemon/runtime/motion.h"
#include "daemon/runtime/perception.h"
#include "daemon/runtime/spsc_queue.h"
#include "drivers/base/clock.h"
#include "drivers/base/latest.h"
#include "nav/statemachine/params.h"
#include "nav/statemachine/step.h"

namespace omninav {

// The wheel command the control thread publishes for the CAN thread (trivial: see mailboxes.h).
struct WheelCommand {
  double v_mps;
  double w_radps;
  Timestamp stamp;  // control-clock time it was computed; stale commands are zeroed
  uint64_t cycle;
};

using CommandQueue = moodycamel::ReaderWriterQueue<ControlCommand>;
using ReplyQueue = moodycamel::ReaderWriterQueue<ControlReply>;

class ControlLoop {
 public:
  struct Options {
    double rate_hz = 100.0;
    double max_speed_mps = 0.4;
    double max_turn_rate_radps = 1.0;
    // Simulation: `clock` must be a SimClock; the loop advances it.
    bool simulation = false;
    double speed_up = 0.0;  // simulated s per wall s; 0 = unpaced
    size_t timing_samples = 1 << 16;
    sm::Params params;
  };

  // Hooks the daemon wires to the other threads. All are called on the control thread.
  struct Hooks {
    // Called after replies were queued, to wake the server thread (an eventfd write).
    std::function<void()> wake_server;
    // Simulation only: called with the cycle's time after the SimClock was advanced to it and
    // before the step; it may block until the results for that time are in (lockstep).
    std::function<void(Timestamp)> before_step;
  };

  // `motion` (may be null: no drives, the wheels are held) and `perception` (may be null: no
  // vision, stereo or storage threads; their requests time out in the state machine) must
  // outlive the loop.
  ControlLoop(Clock& clock, Options options, Hooks hooks, CommandQueue& commands,
              ReplyQueue& replies, MotionBackend* motion, Perception* perception = nullptr);

  // Runs until RequestStop(). Publishes a zero wheel command on the way out.
  void Run();
  void RequestStop() { stop_.store(true, std::memory_order_release); }

  // Any thread.
  const Latest<StateSnapshot>& snapshot() const { return snapshot_; }
  const Latest<WheelCommand>& wheel_command() const { return wheel_; }
  uint64_t cycles() const { return cycles_.load(std::memory_order_acquire); }

  // After Run() returned: lateness of each cycle's wake-up behind its deadline, in µs, and the
  // wall-clock period between consecutive wake-ups (real mode), newest samples_ kept.
  std::vector<float> lateness_us() const;
  std::vector<float> period_us() const;

 private:
  // Turns the next queued user command into the state machine's Command (one per cycle).
  sm::Command NextCommand(ControlCommand* taken);
  // The perception threads' newest results into the step's inputs; a storage/planner answer
  // (kNodeStored, kRoute) first, else the next user command.
  void ReadPerception(sm::Inputs& in);
  void Dispatch(const sm::Effect& e);
  void AnswerDeferred(const sm::Command& answer);
  void Reply(uint64_t token, bool ok, protocol::ErrorCode code, const char* message,
             int64_t node = -1);
  void Step(Timestamp now);
  void HandleEffects(const sm::StepOutput& out, const ControlCommand* taken, Timestamp now);
  void Publish(Timestamp now);

  Clock& clock_;
  Options options_;
  Hooks hooks_;
  CommandQueue& commands_;
  ReplyQueue& replies_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> cycles_{0};
  Latest<StateSnapshot> snapshot_;
  Latest<WheelCommand> wheel_;

  // Control-thread state.
  MotionBackend* motion_;
  Perception* perception_;
  double pan_rad_ = 0;
  sm::State sm_{};
  sm::OdometryInput last_odom_{};
  StateSnapshot state_{};
  bool replies_pending_ = false;
  // Replies that wait for a later answer (node_add waits for storage), by request id.
  struct Deferred {
    uint32_t request_id;
    uint64_t token;
  };
  std::array<Deferred, 16> deferred_{};
  std::vector<float> lateness_, period_;
  size_t timing_count_ = 0;
};

}  // namespace omninav
