// The stereo pair's pan head as a third CiA 402 node of the master, in profile position mode
// (0x6060 = 1). As in the paper, the pan follows the commanded motion so the stereo pair looks
// where the robot is about to go; the obstacle grid is registered through the head's *measured*
// angle (0x6064, latched at SYNC), never through the commanded one.
//
// DiffDriveMaster runs the head's link exactly like a wheel's (NMT reset, boot-up, SDO
// configuration, NMT start, heartbeat both ways, EMCY, the enable ladder, fault reset, reboot ->
// reconfiguration). What is particular to the head lives here, in PanHeadAxis (pure logic, no
// bus):
// * the configuration: mode 1, profile velocity 0x6081, acceleration / deceleration 0x6083 /
//   0x6084, quick stop 0x6085 (option 2), software position limits 0x607D, position window
//   0x6067; RPDO1 = controlword + target position 0x607A, asynchronous (type 255: the drive acts
//   on it at once); TPDO1 = statusword + mode display, TPDO2 = position + velocity actual, both at
//   every SYNC;
// * the set-point handshake of CiA 402: the target goes out with a rising edge of controlword
//   bit 4 (new set-point, with bit 5 "change set immediately" so a moving target is followed),
//   the drive acknowledges with statusword bit 12, the master drops bit 4, the drive drops bit 12,
//   and only then may the next set-point go. A new set-point is sent only when the command moved
//   by more than retarget_threshold_rad from the one the drive holds. A set-point not
//   acknowledged within setpoint_ack_timeout is counted and withdrawn (bit 4 down), then retried;
// * fail-safe: while anything is wrong — command older than command_timeout (stale), no position
//   feedback for feedback_timeout, bus-off, the head not enabled — the controlword carries halt
//   (bit 8): the drive decelerates with 0x6084 and holds where it is. A drive fault is the drive's
//   own reaction (quick stop ramp) and is reset by the ladder after the hold-off.
// Commands are clamped to [min_pan_rad, max_pan_rad] (counted); the same limits are written to the
// drive's 0x607D, so a drive with a confused master still stays inside them.
//
// Thread-safety: like DiffDriveMaster, one thread (the CAN thread or the simulation stepper).
#pragma once

#include <cstdint>
#include <vector>

#include "drivers/base/status.h"
#include "drivers/base/time.h"
#include "drivers/motor/cia402.h"
#include "drivers/motor/sdo_client.h"

namespace omninav::motor {

struct PanHeadOptions {
  uint8_t node_id = 0;             // 0: no head on this bus
  int32_t counts_per_rev = 16384;  // encoder counts per pan revolution (after the gearbox)
  bool inverted = false;           // true if a positive (leftward) pan makes the counts decrease
  double min_pan_rad = -1.4;       // software limits, also written to 0x607D
  double max_pan_rad = 1.4;
  double max_speed_radps = 3.0;           // 0x6081
  double accel_radps2 = 12.0;             // 0x6083
  double decel_radps2 = 12.0;             // 0x6084 (also the halt ramp)
  double quick_stop_decel_radps2 = 30.0;  // 0x6085
  double target_window_rad = 0.004;       // 0x6067: "target reached" within this
  double retarget_threshold_rad = 0.002;  // smaller command changes send no new set-point
  Duration command_timeout{std::chrono::milliseconds(300)};  // stale command -> halt
  Duration feedback_timeout{std::chrono::milliseconds(50)};  // no TPDO2 -> halt
  Duration setpoint_ack_timeout{std::chrono::milliseconds(100)};

  bool present() const { return node_id != 0; }
  Status Validate() const;
  int32_t rad_to_counts(double rad) const;
  double counts_to_rad(double counts) const;
  uint32_t rate_to_counts(double radps) const;  // magnitudes for 0x6081..0x6085
};

// A snapshot of the head (trivially copyable: part of MotorState, fits Latest<>).
struct PanHeadState {
  bool present = false;
  uint32_t stop_reasons = 0;  // stop:: bits; kOdometryLoss means "no position feedback"
  bool motion_allowed = false;
  bool position_valid = false;  // a TPDO2 within feedback_timeout
  double position_rad = 0;      // measured (0x6064) at the last SYNC
  double velocity_radps = 0;    // measured (0x606C)
  Timestamp position_stamp{0};  // the SYNC the position was latched at
  double commanded_rad = 0;     // the newest command, after clamping
  double setpoint_rad = 0;      // the set-point the drive acknowledged last
  bool setpoint_held = false;   // the drive holds a set-point from this master
  bool target_reached = false;  // statusword bit 10
  bool at_limit = false;        // statusword bit 11 (target clamped by the drive's 0x607D)
  bool halted = false;          // the last controlword carried halt
  uint64_t setpoints_sent = 0;
  uint64_t setpoints_acknowledged = 0;
  uint64_t setpoint_timeouts = 0;
  uint64_t commands_clamped = 0;
  uint64_t bad_commands = 0;  // NaN / inf
  uint64_t feedback_frames = 0;
};

// The head's set-point handshake, command and feedback; DiffDriveMaster feeds it.
class PanHeadAxis {
 public:
  explicit PanHeadAxis(const PanHeadOptions& o) : o_(o) {}

  // The SDO configuration of the head drive (mode 1 objects and limits; the master adds the
  // communication objects it writes to every drive).
  std::vector<SdoTransfer> ModeObjects() const;

  // The newest pan command (rad, left positive) at `now`; false if it was not finite.
  bool command(double pan_rad, Timestamp now);
  // A TPDO2 from the head (position / velocity actual latched at the SYNC of `sync_time`).
  void on_feedback(int32_t position, int32_t velocity, Timestamp sync_time);
  // The statusword the drive reported last; drives the handshake.
  void on_statusword(uint16_t sw) { statusword_ = sw; }
  // The drive left operation enabled, was reset or lost: it holds no set-point of ours any more.
  void reset_handshake();

  // Why the head must not move now (stop:: bits of the head's own; the master adds its shared
  // ones: not running, link, fault, bus-off).
  uint32_t own_stop_reasons(Timestamp now) const;
  // The controlword bits to add to "enable operation" and the target position to send, given
  // whether motion is allowed now. Advances the handshake.
  uint16_t setpoint_bits(Timestamp now, bool allowed, int32_t* target_counts);

  void fill(PanHeadState* s, Timestamp now) const;
  const PanHeadOptions& options() const { return o_; }

 private:
  enum class Handshake : uint8_t { kIdle, kWaitAck, kWaitAckClear };

  PanHeadOptions o_;
  bool have_command_ = false;
  double command_rad_ = 0;
  Timestamp command_time_{0};
  uint16_t statusword_ = 0;
  Handshake hs_ = Handshake::kIdle;
  Timestamp hs_since_{0};
  int32_t hs_target_ = 0;    // the set-point in flight (or last sent)
  int32_t held_target_ = 0;  // the set-point the drive acknowledged
  bool held_ = false;
  bool have_feedback_ = false;
  int32_t position_ = 0, velocity_ = 0;
  Timestamp feedback_time_{0};
  bool halted_ = false;
  uint64_t sent_ = 0, acked_ = 0, timeouts_ = 0, clamped_ = 0, bad_ = 0, feedback_frames_ = 0;
};

}  // namespace omninav::motor
