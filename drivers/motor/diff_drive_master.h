// DiffDriveMaster: the CANopen CiA 402 master for the robot's two wheel drives (profile velocity
// mode), and the place where motion is made fail-safe.
//
// Bring-up, per drive and independently: NMT reset node -> boot-up seen -> SDO configuration in
// pre-operational (device type is CiA 402, mode 3, ramps 0x6083/0x6084/0x6085, producer heartbeat
// 0x1017, consumer heartbeat 0x1016 on the master, explicit RPDO1/TPDO1/TPDO2 mappings with
// transmission type 1) -> NMT start -> the enable ladder, one hop per cycle, each hop confirmed by
// the statusword: (fault -> 0x0080) -> 0x0006 -> 0x0007 -> 0x000F. A boot-up that comes before
// the reset was sent (the drive powered up with the master, between start() and the first step)
// starts the configuration at once: the node is pre-operational on its defaults, so it gets no
// reset, and a trace of that bring-up shows none. From the first step the master
// sends SYNC every cycle and its heartbeat every master_heartbeat; after each SYNC each
// operational drive gets RPDO1 (controlword, target velocity) and answers with TPDO1 (statusword,
// mode display) and TPDO2 (position, velocity latched at that SYNC), which feed the odometry.
//
// Fail-safe: both target velocities are zero unless every one of these holds — the master is
// running, both drives are operational and in operation enabled, the bus is not off, the last
// command is younger than command_timeout (deadman), and the odometry is younger than
// odometry_timeout. Every reason is reported in MotorState::stop_reasons. A drive fault is reset
// after fault_reset_holdoff; a rebooted drive (boot-up seen) is reconfigured; a silent drive is
// reset. shutdown() quick-stops, disables and puts the drives in pre-operational. If this process
// dies, the drives' own heartbeat consumers stop the wheels.
//
// Bad input from the bus (unknown identifiers, wrong DLC, RTR/extended frames, garbage or unasked
// SDO replies, EMCY floods) is counted per kind and logged once per kind; it never changes a
// target velocity.
//
// Time: the master has no clock of its own. step(now) sends whatever is due at `now`; on_frame()
// uses the frame's receive timestamp. Both must be on the same time line (CLOCK_MONOTONIC in the
// daemon, SimClock in the simulation), which keeps tests deterministic.
//
// The stereo pan head (options.head.node_id != 0) is a third node of this master, in profile
// position mode: same link handling, SYNC and heartbeat; its own set-point handshake and
// fail-safe (pan_head.h). Its stop reasons are its own: a head problem never stops the wheels
// (the navigation decides what a blind stereo pair means), and a wheel problem never halts the
// head.
//
// Thread-safety: not thread-safe. Every method is called from one thread — the daemon's CAN
// thread (which reads the control thread's Latest<WheelCommand> and calls set_wheel_velocities()
// and set_pan_target(), and publishes state()/odometry() through Latest<>), or the simulation
// stepper.
#pragma once

#include <linux/can.h>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "drivers/base/log.h"
#include "drivers/base/status.h"
#include "drivers/can/can_bus.h"
#include "drivers/motor/cia402.h"
#include "drivers/motor/odometry.h"
#include "drivers/motor/pan_head.h"
#include "drivers/motor/sdo_client.h"

namespace omninav::motor {

using std::chrono::milliseconds;

struct DiffDriveOptions {
  uint8_t master_node_id = 0x7F;
  uint8_t left_node_id = 1;
  uint8_t right_node_id = 2;
  WheelGeometry geometry;  // radius, track, counts per revolution, inverted drives

  Duration cycle{milliseconds(10)};  // SYNC period
  Duration master_heartbeat{milliseconds(100)};
  uint16_t drive_heartbeat_ms = 100;         // 0x1017 on the drives
  uint16_t drive_consumer_timeout_ms = 300;  // 0x1016: the drives stop if the master is silent
  Duration drive_heartbeat_timeout{milliseconds(350)};  // the master's view of a silent drive

  double max_wheel_speed_radps = 20.0;    // commands are clamped to this
  double accel_radps2 = 20.0;             // 0x6083
  double decel_radps2 = 20.0;             // 0x6084
  double quick_stop_decel_radps2 = 60.0;  // 0x6085

  Duration command_timeout{milliseconds(200)};  // deadman
  Duration odometry_timeout{milliseconds(50)};
  Duration sdo_timeout{milliseconds(50)};
  int sdo_retries = 3;
  Duration boot_timeout{milliseconds(1000)};  // NMT reset -> boot-up
  Duration start_timeout{milliseconds(500)};  // NMT start -> operational
  Duration retry_holdoff{milliseconds(500)};  // after a failed configuration or a lost drive
  Duration fault_reset_holdoff{milliseconds(300)};
  Duration bus_off_holdoff{milliseconds(200)};  // clean traffic needed after a bus-off
  Duration shutdown_timeout{milliseconds(500)};
  int tx_retries = 2;  // immediate re-sends of a frame refused with -ENOBUFS, per frame

  PanHeadOptions head;  // the stereo pan head; head.node_id = 0: none

  Status Validate() const;
};

enum class MasterPhase : uint8_t { kIdle, kRunning, kShuttingDown, kShutDown };

// Where the master is with one drive.
enum class DriveLink : uint8_t {
  kIdle,         // nothing sent yet (or waiting out a retry hold-off)
  kWaitBoot,     // NMT reset sent, waiting for the boot-up message
  kConfiguring,  // SDO configuration running
  kStarting,     // NMT start sent, waiting for it to become operational
  kOperational,  // PDOs flowing; the enable ladder runs
  kLost,         // heartbeat timed out, or configuration failed; reset after the hold-off
};
const char* ToString(DriveLink link);

// Why the wheels are held at zero (bits of MotorState::stop_reasons).
namespace stop {
inline constexpr uint32_t kNotRunning = 1u << 0;     // not started, or shutting down
inline constexpr uint32_t kDriveNotReady = 1u << 1;  // not configured / not operational
inline constexpr uint32_t kNotEnabled = 1u << 2;     // ladder not at operation enabled yet
inline constexpr uint32_t kDriveFault = 1u << 3;
inline constexpr uint32_t kDeadman = 1u << 4;  // no command, or the last one is stale
inline constexpr uint32_t kBusOff = 1u << 5;
inline constexpr uint32_t kOdometryLoss = 1u << 6;
inline constexpr uint32_t kDriveLost = 1u << 7;  // heartbeat timeout
}  // namespace stop

struct DriveStatus {
  uint8_t node_id = 0;
  DriveLink link = DriveLink::kIdle;
  NmtState nmt = NmtState::kUnknown;
  PowerState power = PowerState::kUnknown;
  uint16_t statusword = 0;
  int8_t mode_display = 0;
  uint16_t controlword = 0;     // last sent
  int32_t target_velocity = 0;  // last sent, drive units (counts/s); wheels
  int32_t target_position = 0;  // last sent, counts; the pan head
  int32_t position = 0;         // last TPDO2
  int32_t velocity = 0;
  uint16_t last_emcy_code = 0;
  uint32_t boot_ups = 0;        // boot-up messages seen
  uint32_t configurations = 0;  // completed configurations
  uint32_t config_failures = 0;
  uint32_t faults = 0;        // entries into fault
  uint32_t fault_resets = 0;  // fault-reset edges sent
  uint32_t heartbeat_losses = 0;
  uint32_t last_sdo_abort = 0;
  Timestamp last_heartbeat{0};
};

// Counters of the bus traffic; bad_* kinds are also logged once each.
struct MasterCounters {
  uint64_t sync_sent = 0;
  uint64_t rpdo_sent = 0;
  uint64_t heartbeats_sent = 0;
  uint64_t tx_errors = 0;  // frames the bus refused after the retries
  uint64_t frames_received = 0;
  uint64_t emcy_received = 0;
  uint64_t bus_off_events = 0;
  uint64_t error_passive_events = 0;
  uint64_t other_error_events = 0;
  uint64_t odometry_frames_expected = 0;
  uint64_t odometry_frames_lost = 0;
  uint64_t odometry_updates = 0;
  uint64_t bad_unknown_id = 0;
  uint64_t bad_dlc = 0;
  uint64_t bad_frame_format = 0;  // RTR or extended identifiers
  uint64_t bad_sdo = 0;           // unparsable or not answering the transfer in flight
  uint64_t unexpected_sdo = 0;    // SDO reply when nothing was asked
  uint64_t bad_heartbeat = 0;     // unknown NMT state byte
  uint64_t bad_command = 0;       // NaN/inf wheel velocity commands
};

// A snapshot for the daemon (trivially copyable: fits Latest<MotorState>).
struct MotorState {
  Timestamp stamp{0};
  MasterPhase phase = MasterPhase::kIdle;
  uint32_t stop_reasons = stop::kNotRunning;
  bool motion_allowed = false;
  bool bus_off = false;
  std::array<DriveStatus, 2> drives{};  // [0] left, [1] right
  MasterCounters counters;
  DriveStatus head_drive{};  // the pan head's link (when head.present)
  PanHeadState head;
};

class DiffDriveMaster {
 public:
  // `bus` must outlive the master. Validate() the options first: the constructor asserts nothing
  // and start() refuses invalid options.
  DiffDriveMaster(can::CanBus& bus, const DiffDriveOptions& options);

  // Arms the bring-up; the first step() sends the NMT resets (to the nodes whose boot-up has not
  // been seen since start()). Fails on invalid options.
  Status start();
  // Wheel velocities in rad/s, forward positive for both wheels, from the control thread's newest
  // command; `now` is the command's time (the deadman measures from it). Clamped to
  // max_wheel_speed_radps; NaN/inf count as bad input and command zero.
  void set_wheel_velocities(double left_radps, double right_radps, Timestamp now);
  // The pan head's target angle (rad, positive = left), from the control thread's newest command;
  // `now` is its time (a stale command halts the head). Clamped to the head's limits; NaN/inf
  // count as bad input and are ignored (the last good command stays, and goes stale).
  void set_pan_target(double pan_rad, Timestamp now);
  // Sends what is due at `now`: SYNC, RPDOs, heartbeat, NMT, SDO (re)tries; runs the timeouts.
  void step(Timestamp now);
  // Consumes one received frame or error event.
  void on_frame(const can::CanFrameEvent& ev);
  // Drains the bus into on_frame(); returns the number of events consumed.
  int process_bus();
  // Quick stop, disable, NMT pre-operational; keep calling step() until shut_down().
  void shutdown(Timestamp now);
  bool shut_down() const { return phase_ == MasterPhase::kShutDown; }

  // The next time step() has something to do (SYNC, heartbeat or a timeout).
  Timestamp next_deadline() const;
  MotorState state() const;
  Odometry odometry() const { return odometry_.odometry(); }
  // The head alone (cheaper than state() for the renderer / obstacle registration).
  PanHeadState head_state() const;
  const DiffDriveOptions& options() const { return options_; }

  // The CAN_RAW_FILTER list for a SocketCAN bus carrying this master's traffic.
  static std::vector<can_filter> Filters(const DiffDriveOptions& options);
  // The SDO configuration written to one drive (exposed for tests and documentation).
  static std::vector<SdoTransfer> ConfigurationFor(const DiffDriveOptions& options, uint8_t node);

 private:
  struct Drive {
    DriveStatus s;
    bool inverted = false;
    SdoClient sdo;
    Timestamp deadline{0};  // of the current link phase
    bool tpdo1_seen = false;
    uint64_t tpdo2_seq = 0;  // SYNC sequence of the last TPDO2
    bool tpdo2_pending_check = false;
    Timestamp fault_since{0};
    int fault_reset_cycles = 0;  // >0 while the reset edge is being held
    double command_radps = 0.0;
    Timestamp last_nmt_start{0};
    bool boot_pending = false;  // boot-up seen while we were not ready to act on it
  };

  void send(const can_frame& f);
  void step_drive(Drive& d, Timestamp now);
  void begin_configuration(Drive& d, Timestamp now);
  void pump_sdo(Drive& d, Timestamp now);
  void lose_drive(Drive& d, Timestamp now, const char* why);
  uint16_t ladder(Drive& d, Timestamp now);
  uint32_t compute_stop_reasons(Timestamp now) const;
  void send_rpdos(Timestamp now);
  void on_heartbeat(Drive& d, const can::CanFrameEvent& ev);
  void on_tpdo1(Drive& d, const can::CanFrameEvent& ev);
  void on_tpdo2(Drive& d, const can::CanFrameEvent& ev);
  void on_emcy(Drive& d, const can::CanFrameEvent& ev);
  void on_sdo(Drive& d, const can::CanFrameEvent& ev);
  void on_error(const can::CanFrameEvent& ev);
  void maybe_update_odometry();
  void rebase(Drive& d);
  Drive* find(uint8_t node);
  bool has_head() const { return options_.head.present(); }
  // Every node this master runs: the wheels, then the head if there is one.
  template <typename F>
  void for_each_node(F&& f) {
    for (Drive& d : drives_) f(d);
    if (has_head()) f(head_);
  }
  uint32_t head_stop_reasons(Timestamp now) const;
  void send_head_rpdo(Timestamp now, bool at_sync);
  void send_rpdo1(Drive& d, uint16_t control, int32_t value);

  can::CanBus& bus_;
  DiffDriveOptions options_;
  MasterPhase phase_ = MasterPhase::kIdle;
  std::array<Drive, 2> drives_;
  Drive head_;
  PanHeadAxis head_axis_;
  uint16_t head_sw_seen_ = 0;  // the head's statusword at its previous TPDO1
  OdometryIntegrator odometry_;
  bool started_ = false;
  Timestamp now_{0};
  Timestamp next_sync_{0};
  Timestamp next_heartbeat_{0};
  uint64_t sync_seq_ = 0;
  Timestamp sync_time_{0};
  uint64_t odometry_seq_ = 0;  // SYNC sequence of the last odometry update
  Timestamp last_odometry_{0};
  bool have_command_ = false;
  Timestamp command_time_{0};
  bool bus_off_ = false;
  Timestamp bus_off_since_{0};
  Timestamp shutdown_started_{0};
  uint32_t last_stop_reasons_ = stop::kNotRunning;
  MasterCounters counters_;
  // One log line per kind of bad input; the counters above keep the totals.
  LogCounter log_unknown_id_, log_bad_dlc_, log_bad_format_, log_bad_sdo_, log_unexpected_sdo_,
      log_bad_heartbeat_, log_emcy_, log_tx_error_, log_bad_command_, log_error_passive_;
};

}  // namespace omninav::motor
