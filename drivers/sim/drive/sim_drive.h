// SimDrive: a simulated CANopen CiA 402 wheel drive — the "vcan mock" of shared/design/cia402.md.
//
// It is a real peer on a CanBus (the in-process bus or SocketCAN on vcan0), built the way a drive
// is, so the same master code runs against it in unit tests, in the simulation mode and in the
// HIL VM:
// * NMT: initialising -> boot-up message -> pre-operational; start / stop / pre-operational /
//   reset node / reset communication, for its node-id or all nodes (0).
// * SDO server (expedited) over an object dictionary with access rights; aborts 0x06020000 for an
//   unknown object, 0x06090011 for a wrong sub-index, 0x06010002 for writing a read-only object,
//   0x06070010 for a wrong length, 0x06090030 for a value out of range, 0x08000022 for changing a
//   PDO mapping while the PDO is valid. SDO in pre-operational and operational only.
// * PDOs from the mapping the master wrote (0x1400../0x1600.., 0x1800../0x1A00..): RPDOs in
//   operational only, synchronous ones (transmission type 0..240) applied at the next SYNC;
//   TPDOs of type 1..240 sampled and sent at every n-th SYNC. Vendor defaults are deliberately not
//   what the master wants (RPDO1 maps only the controlword, TPDO3 is on), so a master that trusts
//   defaults fails.
// * Heartbeat producer (0x1017) and consumer (0x1016:01): when the master's heartbeat stops for
//   longer than the consumer time while operational, the drive sends EMCY 0x8130 and faults, which
//   ramps the wheel down with the quick-stop deceleration.
// * The CiA 402 power state machine driven by the controlword (shutdown, switch on, enable,
//   disable, quick stop with option code 2, fault reset on the rising edge of bit 7, halt bit 8);
//   the wheel moves only in operation enabled.
// * A WheelPlant: profile ramps 0x6083/0x6084, quick stop 0x6085, encoder quantisation, noise,
//   slip; position and velocity sampled at SYNC.
// * Modes of operation (0x6060) as the options allow: profile velocity (3, the wheels: target
//   velocity 0x60FF) and/or profile position (1, the stereo pan head): target position 0x607A
//   taken on the rising edge of controlword bit 4 (new set-point), acknowledged with statusword
//   bit 12 until bit 4 falls; bit 5 "change set immediately" (else the new set-point waits for
//   the running move to end), bit 6 relative; a trapezoidal move (PositionProfile) with 0x6081,
//   0x6083, 0x6084; targets beyond the software position limits 0x607D are clamped to them
//   (statusword bit 11, internal limit active); statusword bit 10 once standing within the
//   position window 0x6067 of the target (or stopped by halt, bit 8, which decelerates with 0x6084
//   and resumes the move when it is released).
// * Fault injection: drive fault with EMCY, node death, reboot (boot-up again, defaults, counter
//   restarts). Bus faults (drops, delays, duplicates, error frames, ENOBUFS) come from wrapping
//   its bus in a FaultyCanBus.
//
// Time: like the master, the drive has no clock: step(now) runs its timers, on_frame() uses the
// frame's timestamp.
//
// Thread-safety: one thread (the simulation stepper, or omninav-simdrive's loop).
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "drivers/base/log.h"
#include "drivers/base/time.h"
#include "drivers/can/can_bus.h"
#include "drivers/motor/cia402.h"
#include "drivers/sim/drive/object_dictionary.h"
#include "drivers/sim/drive/wheel_plant.h"

namespace omninav::sim {

struct SimDriveOptions {
  uint8_t node_id = 1;
  Duration boot_time{std::chrono::milliseconds(20)};  // power-on / reboot to boot-up
  Duration reset_time{std::chrono::milliseconds(5)};  // NMT reset to boot-up
  uint32_t device_type = 0x00020192;                  // CiA 402 servo drive
  bool profile_velocity = true;                       // accepts 0x6060 = 3
  bool profile_position = false;                      // accepts 0x6060 = 1
  WheelPlantOptions plant;
};

struct SimDriveStats {
  uint64_t boots = 0;
  uint64_t sync_received = 0;
  uint64_t rpdo_received = 0;
  uint64_t rpdo_bad_length = 0;
  uint64_t tpdo_sent = 0;
  uint64_t sdo_requests = 0;
  uint64_t sdo_aborts_sent = 0;
  uint64_t emcy_sent = 0;
  uint64_t heartbeats_sent = 0;
  uint64_t consumer_timeouts = 0;
  uint64_t fault_resets = 0;
  uint64_t tx_errors = 0;
  uint64_t frames_ignored = 0;  // not for us, or not valid in the current NMT state
};

class SimDrive {
 public:
  // Powers on at `now`: the boot-up message follows after boot_time.
  SimDrive(can::CanBus& bus, const SimDriveOptions& options, Timestamp now);

  int process_bus();
  void on_frame(const can::CanFrameEvent& ev);
  void step(Timestamp now);
  // The next time step() has a timer to run (boot-up, heartbeat, consumer timeout), so a real-time
  // loop can sleep until then or until a frame arrives. Ramps and automatic state changes
  // (quick stop -> switch-on disabled) need step() at least every few milliseconds while the
  // wheel moves; `max_sleep` bounds the answer for that.
  Timestamp next_deadline(Duration max_sleep) const;

  // Fault injection.
  void inject_fault(uint16_t error_code, Timestamp now);  // EMCY + fault reaction
  void kill(Timestamp now);                               // node death: silent from now on
  void reboot(Timestamp now);                             // power cycle
  bool dead() const { return dead_; }

  // Observation (the "plant truth" for tests and the robot plant).
  uint8_t node_id() const { return options_.node_id; }
  motor::NmtState nmt() const { return nmt_; }
  motor::PowerState power() const { return power_; }
  uint16_t statusword() const;
  int8_t mode() const;
  const WheelPlant& plant() const { return plant_; }
  int32_t target_velocity() const;  // what the drive is commanding the plant, counts/s
  // Profile position mode: the set-point being moved to (counts on the drive's counter, after
  // the software limits), and whether one was ever accepted since the last enable.
  double position_target() const { return pp_target_; }
  bool has_position_setpoint() const { return pp_active_; }
  uint64_t setpoints_accepted() const { return pp_accepted_; }
  const SimDriveStats& stats() const { return stats_; }
  const ObjectDictionary& od() const { return od_; }

 private:
  enum class Boot { kRunning, kBooting, kDead };

  void build_dictionary();
  void power_on(Timestamp now, Duration delay, bool application_reset);
  void finish_boot(Timestamp now);
  void send(const can_frame& f);
  void advance_plant(Timestamp t);
  void update_plant_command();
  void set_nmt(motor::NmtState s);

  void on_nmt(const can::CanFrameEvent& ev);
  void on_sync(const can::CanFrameEvent& ev);
  void on_sdo(const can::CanFrameEvent& ev);
  void on_heartbeat(const can::CanFrameEvent& ev);
  bool on_rpdo(const can::CanFrameEvent& ev);
  void apply_rpdo(int i, const uint8_t* data);
  void apply_controlword(uint16_t cw, Timestamp now);
  bool mode_supported(int8_t mode) const;
  bool in_position_mode() const;
  void accept_setpoint(uint16_t cw);
  bool position_target_reached() const;
  void send_tpdos(bool on_sync);
  void enter_fault(uint16_t code, uint8_t error_register, Timestamp now);
  void sdo_abort(uint16_t index, uint8_t sub, uint32_t code);
  // 0 if the write is fine, else the abort code.
  uint32_t check_write(uint16_t index, uint8_t sub, uint32_t value) const;
  uint8_t mapped_bytes(uint16_t map_index, uint32_t* abort) const;

  can::CanBus& bus_;
  SimDriveOptions options_;
  ObjectDictionary od_;
  WheelPlant plant_;
  Boot boot_ = Boot::kBooting;
  bool dead_ = false;
  Timestamp boot_at_{0};
  bool application_reset_ = true;
  motor::NmtState nmt_ = motor::NmtState::kBootUp;
  motor::PowerState power_ = motor::PowerState::kNotReadyToSwitchOn;
  Timestamp plant_time_{0};
  Timestamp now_{0};
  Timestamp next_heartbeat_{0};
  bool consumer_armed_ = false;
  Timestamp last_master_heartbeat_{0};
  uint16_t last_controlword_ = 0;
  bool fault_condition_ = false;
  // Profile position mode.
  double pp_target_ = 0.0;
  bool pp_active_ = false;
  bool pp_ack_ = false;
  bool pp_limited_ = false;
  bool pp_settled_ = true;
  std::optional<double> pp_queued_;  // a set-point that waits for the running move to end
  uint64_t pp_accepted_ = 0;
  // Synchronous RPDOs wait for the next SYNC.
  std::array<std::optional<std::array<uint8_t, 8>>, 4> pending_rpdo_{};
  std::array<uint32_t, 4> tpdo_sync_count_{};
  SimDriveStats stats_;
  LogCounter log_tx_error_;
};

}  // namespace omninav::sim
