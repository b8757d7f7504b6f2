#include "drivers/sim/drive/sim_drive.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "drivers/motor/canopen_frames.h"
#include "drivers/sim/drive/position_profile.h"

namespace omninav::sim {

using namespace omninav::motor;  // NOLINT: protocol constants

namespace {

constexpr const char* kLog = "simdrive";
constexpr uint8_t kErrRegGeneric = 0x01;
constexpr uint8_t kErrRegCommunication = 0x10;
constexpr double kStoppedCountsPerS = 0.5;

bool IsSyncType(uint32_t t) {
  return t <= 240;
}

}  // namespace

SimDrive::SimDrive(can::CanBus& bus, const SimDriveOptions& options, Timestamp now)
    : bus_(bus), options_(options), plant_(options.plant) {
  build_dictionary();
  plant_time_ = now;
  now_ = now;
  power_on(now, options_.boot_time, /*application_reset=*/true);
}

void SimDrive::build_dictionary() {
  const uint8_t n = options_.node_id;
  od_.add(od::kDeviceType, 0, 4, Access::kConst, options_.device_type);
  od_.add(od::kErrorRegister, 0, 1, Access::kReadOnly, 0);
  od_.add(od::kConsumerHeartbeat, 0, 1, Access::kConst, 1);
  od_.add(od::kConsumerHeartbeat, 1, 4, Access::kReadWrite, 0);
  od_.add(od::kProducerHeartbeat, 0, 2, Access::kReadWrite, 0);
  for (uint16_t i = 0; i < 4; ++i) {
    // Vendor defaults: RPDO1 valid with only the controlword (type 255), the rest invalid.
    const uint32_t rpdo_cob = cob::kRpdo1 + 0x100u * i + n;
    od_.add(static_cast<uint16_t>(od::kRpdo1Comm + i), 0, 1, Access::kConst, 2);
    od_.add(static_cast<uint16_t>(od::kRpdo1Comm + i), 1, 4, Access::kReadWrite,
            i == 0 ? rpdo_cob : (kPdoCobIdInvalid | rpdo_cob));
    od_.add(static_cast<uint16_t>(od::kRpdo1Comm + i), 2, 1, Access::kReadWrite, 255);
    od_.add(static_cast<uint16_t>(od::kRpdo1Map + i), 0, 1, Access::kReadWrite, i == 0 ? 1 : 0);
    for (uint8_t s = 1; s <= 8; ++s)
      od_.add(static_cast<uint16_t>(od::kRpdo1Map + i), s, 4, Access::kReadWrite,
              (i == 0 && s == 1) ? PdoMapEntry(od::kControlword, 0, 16) : 0);
    // TPDO1: statusword on change (type 255); TPDO3: velocity at every SYNC. TPDO2/4 invalid.
    const uint32_t tpdo_cob = cob::kTpdo1 + 0x100u * i + n;
    const bool valid = i == 0 || i == 2;
    od_.add(static_cast<uint16_t>(od::kTpdo1Comm + i), 0, 1, Access::kConst, 2);
    od_.add(static_cast<uint16_t>(od::kTpdo1Comm + i), 1, 4, Access::kReadWrite,
            valid ? tpdo_cob : (kPdoCobIdInvalid | tpdo_cob));
    od_.add(static_cast<uint16_t>(od::kTpdo1Comm + i), 2, 1, Access::kReadWrite, i == 2 ? 1 : 255);
    od_.add(static_cast<uint16_t>(od::kTpdo1Map + i), 0, 1, Access::kReadWrite, valid ? 1 : 0);
    for (uint8_t s = 1; s <= 8; ++s) {
      uint32_t def = 0;
      if (s == 1 && i == 0) def = PdoMapEntry(od::kStatusword, 0, 16);
      if (s == 1 && i == 2) def = PdoMapEntry(od::kVelocityActual, 0, 32);
      od_.add(static_cast<uint16_t>(od::kTpdo1Map + i), s, 4, Access::kReadWrite, def);
    }
  }
  od_.add(0x603F, 0, 2, Access::kReadOnly, 0);  // error code
  od_.add(od::kControlword, 0, 2, Access::kReadWrite, 0, true);
  od_.add(od::kStatusword, 0, 2, Access::kReadOnly, 0, true);
  od_.add(od::kQuickStopOptionCode, 0, 2, Access::kReadWrite, 2);
  od_.add(od::kModesOfOperation, 0, 1, Access::kReadWrite, 0, true);
  od_.add(od::kModesOfOperationDisplay, 0, 1, Access::kReadOnly, 0, true);
  od_.add(od::kPositionActual, 0, 4, Access::kReadOnly, 0, true);
  od_.add(od::kVelocityActual, 0, 4, Access::kReadOnly, 0, true);
  od_.add(od::kProfileAcceleration, 0, 4, Access::kReadWrite, 0);
  od_.add(od::kProfileDeceleration, 0, 4, Access::kReadWrite, 0);
  od_.add(od::kQuickStopDeceleration, 0, 4, Access::kReadWrite, 0);
  od_.add(od::kTargetVelocity, 0, 4, Access::kReadWrite, 0, true);
  od_.add(od::kTargetPosition, 0, 4, Access::kReadWrite, 0, true);
  od_.add(od::kProfileVelocity, 0, 4, Access::kReadWrite, 0, true);
  od_.add(od::kPositionWindow, 0, 4, Access::kReadWrite, 10);
  od_.add(od::kSoftwarePositionLimit, 0, 1, Access::kConst, 2);
  od_.add(od::kSoftwarePositionLimit, 1, 4, Access::kReadWrite, 0x80000000u);  // INT32_MIN
  od_.add(od::kSoftwarePositionLimit, 2, 4, Access::kReadWrite, 0x7FFFFFFFu);  // INT32_MAX
}

void SimDrive::power_on(Timestamp now, Duration delay, bool application_reset) {
  boot_ = Boot::kBooting;
  boot_at_ = now + delay;
  application_reset_ = application_reset;
  nmt_ = NmtState::kBootUp;
  consumer_armed_ = false;
  pending_rpdo_ = {};
  tpdo_sync_count_ = {};
}

void SimDrive::finish_boot(Timestamp now) {
  if (application_reset_) {
    od_.reset();
    power_ = PowerState::kNotReadyToSwitchOn;
    fault_condition_ = false;
    last_controlword_ = 0;
    plant_.restart_counter();
  } else {
    od_.reset(0x1000, 0x1FFF);  // communication objects only
  }
  boot_ = Boot::kRunning;
  ++stats_.boots;
  set_nmt(NmtState::kPreOperational);
  send(EncodeHeartbeat(options_.node_id, NmtState::kBootUp));
  next_heartbeat_ = now;
  // Self-test done: ready for the master's ladder.
  if (power_ == PowerState::kNotReadyToSwitchOn) power_ = PowerState::kSwitchOnDisabled;
  update_plant_command();
}

void SimDrive::set_nmt(NmtState s) {
  const bool leaving_op = nmt_ == NmtState::kOperational && s != NmtState::kOperational;
  nmt_ = s;
  // A drive that loses its PDO master while enabled stops as for a quick stop.
  if (leaving_op && power_ == PowerState::kOperationEnabled) power_ = PowerState::kQuickStopActive;
  update_plant_command();
}

void SimDrive::send(const can_frame& f) {
  if (dead_ || boot_ == Boot::kDead) return;
  const int rc = bus_.send(f);
  if (rc < 0) {
    ++stats_.tx_errors;
    if (log_tx_error_.first())
      OMNI_WARN(kLog, "node %u: send failed: %s (counted from now on)", options_.node_id,
                std::strerror(-rc));
  }
}

int SimDrive::process_bus() {
  int n = 0;
  can::CanFrameEvent ev;
  while (bus_.receive(&ev) == 1) {
    on_frame(ev);
    ++n;
  }
  return n;
}

void SimDrive::advance_plant(Timestamp t) {
  if (t <= plant_time_) return;
  if (in_position_mode() && power_ == PowerState::kOperationEnabled &&
      !(last_controlword_ & cw::kHalt)) {
    ProfileLimits l;
    l.velocity_counts_per_s = od_.get(od::kProfileVelocity, 0);
    l.accel_counts_per_s2 = od_.get(od::kProfileAcceleration, 0);
    l.decel_counts_per_s2 = od_.get(od::kProfileDeceleration, 0);
    pp_settled_ = AdvanceToPosition(plant_, pp_target_, l, options_.plant.max_accel_counts_per_s2,
                                    t - plant_time_);
    if (pp_settled_ && pp_queued_) {
      pp_target_ = *pp_queued_;
      pp_queued_.reset();
      pp_settled_ = false;
    }
  } else {
    plant_.advance(t - plant_time_);
  }
  plant_time_ = t;
  // Automatic transitions once the wheel has stopped.
  const bool stopped = std::abs(plant_.velocity()) < kStoppedCountsPerS;
  if (stopped && power_ == PowerState::kQuickStopActive) {
    power_ = PowerState::kSwitchOnDisabled;
    update_plant_command();
  } else if (stopped && power_ == PowerState::kFaultReactionActive) {
    power_ = PowerState::kFault;
    update_plant_command();
  }
}

int32_t SimDrive::target_velocity() const {
  if (power_ != PowerState::kOperationEnabled) return 0;
  if (last_controlword_ & cw::kHalt) return 0;
  if (static_cast<int8_t>(od_.get(od::kModesOfOperation, 0)) != kModeProfileVelocity) return 0;
  return od_.get_i32(od::kTargetVelocity, 0);
}

bool SimDrive::mode_supported(int8_t m) const {
  return (m == kModeProfileVelocity && options_.profile_velocity) ||
         (m == kModeProfilePosition && options_.profile_position);
}

bool SimDrive::in_position_mode() const {
  return static_cast<int8_t>(od_.get(od::kModesOfOperation, 0)) == kModeProfilePosition;
}

bool SimDrive::position_target_reached() const {
  const double window = od_.get(od::kPositionWindow, 0);
  return std::abs(plant_.counter_position() - pp_target_) <= window &&
         std::abs(plant_.velocity()) < 1.0 && !pp_queued_;
}

void SimDrive::accept_setpoint(uint16_t c) {
  const double raw = od_.get_i32(od::kTargetPosition, 0);
  double goal = (c & cw::kRelative) ? pp_target_ + raw : raw;
  const double lo = od_.get_i32(od::kSoftwarePositionLimit, 1);
  const double hi = od_.get_i32(od::kSoftwarePositionLimit, 2);
  pp_limited_ = goal < lo || goal > hi;
  goal = std::clamp(goal, lo, hi);
  const bool moving = pp_active_ && !position_target_reached();
  if ((c & cw::kChangeSetImmediately) || !moving) {
    pp_target_ = goal;
    pp_queued_.reset();
    pp_settled_ = false;
  } else {
    pp_queued_ = goal;
  }
  pp_active_ = true;
  pp_ack_ = true;
  ++pp_accepted_;
}

void SimDrive::update_plant_command() {
  const double accel = od_.get(od::kProfileAcceleration, 0);
  const double decel = od_.get(od::kProfileDeceleration, 0);
  const double qs = od_.get(od::kQuickStopDeceleration, 0);
  switch (power_) {
    case PowerState::kOperationEnabled:
      if (!in_position_mode())
        plant_.command(target_velocity(), accel, decel);
      else if (last_controlword_ & cw::kHalt)
        plant_.command(0.0, decel, decel);
      // else: the position profile commands the plant as it advances
      break;
    case PowerState::kQuickStopActive:
    case PowerState::kFaultReactionActive:
      plant_.command(0.0, qs, qs);
      break;
    default:
      // Power stage off: the brake stops the wheel as fast as it physically can.
      plant_.command(0.0, 0.0, 0.0);
      break;
  }
}

uint16_t SimDrive::statusword() const {
  uint16_t s = 0;
  switch (power_) {
    case PowerState::kNotReadyToSwitchOn:
    case PowerState::kUnknown:
      s = 0x0000;
      break;
    case PowerState::kSwitchOnDisabled:
      s = 0x0040;
      break;
    case PowerState::kReadyToSwitchOn:
      s = 0x0021 | sw::kVoltageEnabled;
      break;
    case PowerState::kSwitchedOn:
      s = 0x0023 | sw::kVoltageEnabled;
      break;
    case PowerState::kOperationEnabled:
      s = 0x0027 | sw::kVoltageEnabled;
      break;
    case PowerState::kQuickStopActive:
      s = 0x0007 | sw::kVoltageEnabled;
      break;
    case PowerState::kFaultReactionActive:
      s = 0x000F | sw::kVoltageEnabled;
      break;
    case PowerState::kFault:
      s = 0x0008;
      break;
  }
  s |= sw::kRemote;
  if (in_position_mode()) {
    const bool standing = std::abs(plant_.velocity()) < 1.0;
    const bool moving_to_target =
        power_ == PowerState::kOperationEnabled && !(last_controlword_ & cw::kHalt) && pp_active_;
    if (moving_to_target ? position_target_reached() : standing) s |= sw::kTargetReached;
    if (pp_ack_) s |= sw::kSetpointAcknowledge;
    if (pp_limited_) s |= sw::kInternalLimit;
    return s;
  }
  if (std::abs(plant_.velocity() - plant_.target()) < 1.0) s |= sw::kTargetReached;
  if (std::abs(plant_.velocity()) < 1.0) s |= sw::kSpeedZero;
  return s;
}

int8_t SimDrive::mode() const {
  return static_cast<int8_t>(od_.get(od::kModesOfOperation, 0));
}

void SimDrive::step(Timestamp now) {
  if (now > now_) now_ = now;
  advance_plant(now_);
  if (dead_) return;
  if (boot_ == Boot::kBooting) {
    if (now_ >= boot_at_) finish_boot(now_);
    return;
  }
  const uint32_t hb_ms = od_.get(od::kProducerHeartbeat, 0);
  if (hb_ms > 0 && now_ >= next_heartbeat_) {
    send(EncodeHeartbeat(options_.node_id, nmt_));
    ++stats_.heartbeats_sent;
    next_heartbeat_ += std::chrono::milliseconds(hb_ms);
    if (next_heartbeat_ <= now_) next_heartbeat_ = now_ + std::chrono::milliseconds(hb_ms);
  }
  const uint32_t consumer = od_.get(od::kConsumerHeartbeat, 1);
  const uint32_t consumer_ms = consumer & 0xFFFF;
  if (consumer_armed_ && consumer_ms > 0 &&
      now_ - last_master_heartbeat_ > std::chrono::milliseconds(consumer_ms)) {
    consumer_armed_ = false;  // re-armed by the next heartbeat
    ++stats_.consumer_timeouts;
    if (nmt_ == NmtState::kOperational) {
      OMNI_WARN(kLog, "node %u: master heartbeat lost for %u ms: fault", options_.node_id,
                consumer_ms);
      enter_fault(emcy::kHeartbeatLost, kErrRegGeneric | kErrRegCommunication, now_);
      fault_condition_ = false;  // clears once the master is back and resets the fault
    }
  }
}

Timestamp SimDrive::next_deadline(Duration max_sleep) const {
  Timestamp t = now_ + max_sleep;
  if (dead_) return t;
  if (boot_ == Boot::kBooting) return std::min(t, boot_at_);
  if (od_.get(od::kProducerHeartbeat, 0) > 0) t = std::min(t, next_heartbeat_);
  const uint32_t consumer_ms = od_.get(od::kConsumerHeartbeat, 1) & 0xFFFF;
  if (consumer_armed_ && consumer_ms > 0)
    t = std::min(t, last_master_heartbeat_ + std::chrono::milliseconds(consumer_ms) +
                        std::chrono::microseconds(1));
  return t;
}

void SimDrive::enter_fault(uint16_t code, uint8_t error_register, Timestamp now) {
  advance_plant(now);
  od_.set(0x603F, 0, code);
  od_.set(od::kErrorRegister, 0, error_register);
  send(EncodeEmcy(options_.node_id, code, error_register));
  ++stats_.emcy_sent;
  fault_condition_ = true;
  if (power_ != PowerState::kFault) power_ = PowerState::kFaultReactionActive;
  update_plant_command();
  send_tpdos(/*on_sync=*/false);
}

void SimDrive::inject_fault(uint16_t error_code, Timestamp now) {
  if (dead_ || boot_ != Boot::kRunning) return;
  OMNI_NOTICE(kLog, "node %u: injected fault 0x%04X", options_.node_id, error_code);
  enter_fault(error_code, kErrRegGeneric, now);
  // An injected fault is transient: the master's fault reset clears it.
  fault_condition_ = false;
}

void SimDrive::kill(Timestamp now) {
  advance_plant(now);
  dead_ = true;
  boot_ = Boot::kDead;
  power_ = PowerState::kUnknown;
  plant_.command(0.0, 0.0, 0.0);  // no power: the wheel stops (brake)
}

void SimDrive::reboot(Timestamp now) {
  advance_plant(now);
  dead_ = false;
  power_ = PowerState::kNotReadyToSwitchOn;
  plant_.command(0.0, 0.0, 0.0);
  power_on(now, options_.boot_time, /*application_reset=*/true);
}

void SimDrive::on_frame(const can::CanFrameEvent& ev) {
  if (ev.timestamp > now_) now_ = ev.timestamp;
  if (dead_ || boot_ != Boot::kRunning || ev.is_error() || ev.is_rtr() || ev.is_extended()) return;
  const uint32_t id = ev.id();
  const uint8_t n = options_.node_id;
  if (id == cob::kNmt) {
    on_nmt(ev);
  } else if (id == cob::kSync) {
    on_sync(ev);
  } else if (id == cob::kSdoRequest + n) {
    on_sdo(ev);
  } else if ((id & cob::kFunctionMask) == cob::kHeartbeat) {
    on_heartbeat(ev);
  } else if (!on_rpdo(ev)) {
    ++stats_.frames_ignored;
  }
}

void SimDrive::on_nmt(const can::CanFrameEvent& ev) {
  if (ev.frame.len != 2) return;
  const uint8_t target = ev.frame.data[1];
  if (target != 0 && target != options_.node_id) return;
  switch (static_cast<NmtCommand>(ev.frame.data[0])) {
    case NmtCommand::kStart:
      set_nmt(NmtState::kOperational);
      break;
    case NmtCommand::kStop:
      set_nmt(NmtState::kStopped);
      break;
    case NmtCommand::kEnterPreOperational:
      set_nmt(NmtState::kPreOperational);
      break;
    case NmtCommand::kResetNode:
      advance_plant(ev.timestamp);
      power_ = PowerState::kNotReadyToSwitchOn;
      update_plant_command();
      power_on(ev.timestamp, options_.reset_time, /*application_reset=*/true);
      break;
    case NmtCommand::kResetCommunication:
      power_on(ev.timestamp, options_.reset_time, /*application_reset=*/false);
      break;
    default:
      ++stats_.frames_ignored;
      break;
  }
}

void SimDrive::on_heartbeat(const can::CanFrameEvent& ev) {
  const uint32_t consumer = od_.get(od::kConsumerHeartbeat, 1);
  const uint8_t watched = static_cast<uint8_t>((consumer >> 16) & 0x7F);
  if (watched == 0 || ev.id() != cob::kHeartbeat + watched || ev.frame.len < 1) {
    ++stats_.frames_ignored;
    return;
  }
  consumer_armed_ = true;
  last_master_heartbeat_ = ev.timestamp;
}

void SimDrive::on_sync(const can::CanFrameEvent& ev) {
  ++stats_.sync_received;
  if (nmt_ != NmtState::kOperational) return;
  // Synchronous RPDOs received since the last SYNC take effect now.
  for (int i = 0; i < 4; ++i) {
    if (pending_rpdo_[static_cast<size_t>(i)]) {
      auto data = *pending_rpdo_[static_cast<size_t>(i)];
      pending_rpdo_[static_cast<size_t>(i)].reset();
      apply_rpdo(i, data.data());
    }
  }
  advance_plant(ev.timestamp);  // sample at SYNC
  send_tpdos(/*on_sync=*/true);
}

uint8_t SimDrive::mapped_bytes(uint16_t map_index, uint32_t* abort) const {
  const uint32_t count = od_.get(map_index, 0);
  uint32_t bits = 0;
  for (uint8_t s = 1; s <= count && s <= 8; ++s) {
    const uint32_t e = od_.get(map_index, s);
    const OdEntry* target = od_.find(static_cast<uint16_t>(e >> 16), static_cast<uint8_t>(e >> 8));
    if (!target || !target->pdo_mappable || (e & 0xFF) != target->size * 8u) {
      if (abort) *abort = sdo_abort::kCannotMap;
      return 0;
    }
    bits += e & 0xFF;
  }
  if (bits > 64) {
    if (abort) *abort = sdo_abort::kMappingTooLong;
    return 0;
  }
  if (abort) *abort = 0;
  return static_cast<uint8_t>(bits / 8);
}

bool SimDrive::on_rpdo(const can::CanFrameEvent& ev) {
  for (int i = 0; i < 4; ++i) {
    const uint16_t comm = static_cast<uint16_t>(od::kRpdo1Comm + i);
    const uint32_t cob_id = od_.get(comm, 1);
    if ((cob_id & kPdoCobIdInvalid) || (cob_id & CAN_SFF_MASK) != ev.id()) continue;
    if (nmt_ != NmtState::kOperational) return true;  // PDOs only in operational
    const uint8_t want = mapped_bytes(static_cast<uint16_t>(od::kRpdo1Map + i), nullptr);
    if (ev.frame.len < want || want == 0) {
      ++stats_.rpdo_bad_length;
      send(EncodeEmcy(options_.node_id, emcy::kPdoLength, kErrRegCommunication));
      ++stats_.emcy_sent;
      return true;
    }
    ++stats_.rpdo_received;
    const uint32_t type = od_.get(comm, 2);
    std::array<uint8_t, 8> data{};
    // A classic frame carries at most 8 bytes; a corrupt len (fuzzing found one) must not overrun.
    std::memcpy(data.data(), ev.frame.data, std::min<size_t>(ev.frame.len, data.size()));
    if (IsSyncType(type)) {
      pending_rpdo_[static_cast<size_t>(i)] = data;
    } else {
      apply_rpdo(i, data.data());
    }
    return true;
  }
  return false;
}

void SimDrive::apply_rpdo(int i, const uint8_t* data) {
  const uint16_t map = static_cast<uint16_t>(od::kRpdo1Map + i);
  const uint32_t count = od_.get(map, 0);
  size_t offset = 0;
  bool control_written = false;
  uint16_t control = 0;
  for (uint8_t s = 1; s <= count && s <= 8; ++s) {
    const uint32_t e = od_.get(map, s);
    const uint16_t index = static_cast<uint16_t>(e >> 16);
    const uint8_t sub = static_cast<uint8_t>(e >> 8);
    const size_t bytes = (e & 0xFF) / 8;
    uint32_t v = 0;
    for (size_t b = 0; b < bytes && offset + b < 8; ++b)
      v |= static_cast<uint32_t>(data[offset + b]) << (8 * b);
    offset += bytes;
    if (index == od::kControlword) {
      control_written = true;
      control = static_cast<uint16_t>(v);
    } else {
      od_.set(index, sub, v);
    }
  }
  if (control_written) apply_controlword(control, plant_time_);
  update_plant_command();
}

void SimDrive::apply_controlword(uint16_t c, Timestamp now) {
  advance_plant(now);
  const uint16_t previous = last_controlword_;
  last_controlword_ = c;
  od_.set(od::kControlword, 0, c);
  const bool disable_voltage = (c & 0x82) == 0x00;
  const bool quick_stop = (c & 0x86) == 0x02;
  const bool shutdown = (c & 0x87) == 0x06;
  const bool switch_on = (c & 0x8F) == 0x07;
  const bool enable = (c & 0x8F) == 0x0F;
  const bool fault_reset_edge = (c & cw::kFaultReset) && !(previous & cw::kFaultReset);
  switch (power_) {
    case PowerState::kSwitchOnDisabled:
      if (shutdown) power_ = PowerState::kReadyToSwitchOn;
      break;
    case PowerState::kReadyToSwitchOn:
      if (switch_on)
        power_ = PowerState::kSwitchedOn;
      else if (disable_voltage || quick_stop)
        power_ = PowerState::kSwitchOnDisabled;
      break;
    case PowerState::kSwitchedOn:
      if (enable) {
        if (mode_supported(static_cast<int8_t>(od_.get(od::kModesOfOperation, 0)))) {
          power_ = PowerState::kOperationEnabled;
          // Profile position: no motion until the master gives a set-point.
          pp_target_ = plant_.counter_position();
          pp_active_ = pp_ack_ = pp_limited_ = false;
          pp_queued_.reset();
        }
      } else if (shutdown) {
        power_ = PowerState::kReadyToSwitchOn;
      } else if (disable_voltage || quick_stop) {
        power_ = PowerState::kSwitchOnDisabled;
      }
      break;
    case PowerState::kOperationEnabled:
      if (switch_on)
        power_ = PowerState::kSwitchedOn;
      else if (shutdown)
        power_ = PowerState::kReadyToSwitchOn;
      else if (disable_voltage)
        power_ = PowerState::kSwitchOnDisabled;
      else if (quick_stop)
        power_ = PowerState::kQuickStopActive;
      break;
    case PowerState::kQuickStopActive:
      if (disable_voltage) power_ = PowerState::kSwitchOnDisabled;
      break;
    case PowerState::kFault:
      if (fault_reset_edge && !fault_condition_) {
        power_ = PowerState::kSwitchOnDisabled;
        od_.set(0x603F, 0, 0);
        od_.set(od::kErrorRegister, 0, 0);
        ++stats_.fault_resets;
        send(EncodeEmcy(options_.node_id, emcy::kNoError, 0));
        ++stats_.emcy_sent;
      }
      break;
    default:
      break;
  }
  if (in_position_mode() && power_ == PowerState::kOperationEnabled) {
    // The set-point handshake: a rising edge of bit 4 takes 0x607A; the acknowledge (statusword
    // bit 12) stays up until the master drops bit 4.
    if ((c & cw::kNewSetpoint) && !(previous & cw::kNewSetpoint)) accept_setpoint(c);
    if (!(c & cw::kNewSetpoint)) pp_ack_ = false;
  } else {
    pp_ack_ = false;
  }
  update_plant_command();
}

void SimDrive::send_tpdos(bool on_sync) {
  if (nmt_ != NmtState::kOperational) return;
  od_.set(od::kStatusword, 0, statusword());
  od_.set(od::kModesOfOperationDisplay, 0, od_.get(od::kModesOfOperation, 0));
  od_.set(od::kPositionActual, 0, static_cast<uint32_t>(plant_.position_counts()));
  od_.set(od::kVelocityActual, 0, static_cast<uint32_t>(plant_.velocity_counts_per_s()));
  for (int i = 0; i < 4; ++i) {
    const uint16_t comm = static_cast<uint16_t>(od::kTpdo1Comm + i);
    const uint32_t cob_id = od_.get(comm, 1);
    if (cob_id & kPdoCobIdInvalid) continue;
    const uint32_t type = od_.get(comm, 2);
    if (on_sync) {
      if (type == 0 || type > 240) continue;
      auto& count = tpdo_sync_count_[static_cast<size_t>(i)];
      if (++count < type) continue;
      count = 0;
    } else if (type < 254) {
      continue;  // event-driven TPDOs only
    }
    const uint16_t map = static_cast<uint16_t>(od::kTpdo1Map + i);
    if (mapped_bytes(map, nullptr) == 0) continue;
    can_frame f{};
    f.can_id = cob_id & CAN_SFF_MASK;
    size_t offset = 0;
    const uint32_t count = od_.get(map, 0);
    for (uint8_t s = 1; s <= count && s <= 8; ++s) {
      const uint32_t e = od_.get(map, s);
      const uint32_t v = od_.get(static_cast<uint16_t>(e >> 16), static_cast<uint8_t>(e >> 8));
      const size_t bytes = (e & 0xFF) / 8;
      for (size_t b = 0; b < bytes && offset < 8; ++b)
        f.data[offset++] = static_cast<uint8_t>(v >> (8 * b));
    }
    f.len = static_cast<uint8_t>(offset);
    send(f);
    ++stats_.tpdo_sent;
  }
}

void SimDrive::sdo_abort(uint16_t index, uint8_t sub, uint32_t code) {
  SdoMessage m;
  m.kind = SdoMessage::Kind::kAbort;
  m.index = index;
  m.sub = sub;
  m.value = code;
  can_frame f = EncodeSdo(options_.node_id, m);
  f.can_id = cob::kSdoResponse + options_.node_id;  // aborts from the server go server->client
  send(f);
  ++stats_.sdo_aborts_sent;
}

uint32_t SimDrive::check_write(uint16_t index, uint8_t sub, uint32_t value) const {
  const uint16_t pdo_comm = index & 0xFF00;
  // PDO mapping: only while the PDO is invalid; entries must name mappable objects.
  if ((pdo_comm == 0x1600 || pdo_comm == 0x1A00) && (index & 0xFF) < 4) {
    const uint16_t comm = static_cast<uint16_t>(index - 0x200);
    if (!(od_.get(comm, 1) & kPdoCobIdInvalid)) return sdo_abort::kDeviceState;
    if (sub == 0) {
      if (value > 8) return sdo_abort::kValueRange;
      // The entries 1..value must map to something real, in at most 64 bits.
      uint32_t bits = 0;
      for (uint8_t s = 1; s <= value; ++s) {
        const uint32_t e = od_.get(index, s);
        const OdEntry* t = od_.find(static_cast<uint16_t>(e >> 16), static_cast<uint8_t>(e >> 8));
        if (!t || !t->pdo_mappable || (e & 0xFF) != t->size * 8u) return sdo_abort::kCannotMap;
        bits += e & 0xFF;
      }
      if (bits > 64) return sdo_abort::kMappingTooLong;
    } else {
      const OdEntry* t =
          od_.find(static_cast<uint16_t>(value >> 16), static_cast<uint8_t>(value >> 8));
      if (value != 0 && (!t || !t->pdo_mappable || (value & 0xFF) != t->size * 8u))
        return sdo_abort::kCannotMap;
    }
    return 0;
  }
  if ((pdo_comm == 0x1400 || pdo_comm == 0x1800) && (index & 0xFF) < 4) {
    if (sub == 2 && value > 240 && value < 254) return sdo_abort::kValueRange;
    if (sub == 1) {
      // Changing the COB-ID of a valid PDO is not allowed (make it invalid first).
      const uint32_t current = od_.get(index, 1);
      if (!(current & kPdoCobIdInvalid) && !(value & kPdoCobIdInvalid) &&
          (current & CAN_SFF_MASK) != (value & CAN_SFF_MASK))
        return sdo_abort::kValueRange;
    }
    return 0;
  }
  if (index == od::kModesOfOperation) {
    if (!mode_supported(static_cast<int8_t>(value))) return sdo_abort::kValueRange;
  }
  if (index == od::kQuickStopOptionCode && value > 8) return sdo_abort::kValueRange;
  return 0;
}

void SimDrive::on_sdo(const can::CanFrameEvent& ev) {
  if (nmt_ != NmtState::kPreOperational && nmt_ != NmtState::kOperational) return;
  ++stats_.sdo_requests;
  if (ev.frame.len != 8) return;  // not an SDO: a real server ignores it
  const auto req = DecodeSdoRequest(ev.frame);
  const uint16_t raw_index = GetU16(ev.frame.data + 1);
  const uint8_t raw_sub = ev.frame.data[3];
  if (!req) {
    sdo_abort(raw_index, raw_sub, sdo_abort::kBadCommand);
    return;
  }
  if (req->kind == SdoMessage::Kind::kAbort) return;
  if (!od_.has_index(req->index)) return sdo_abort(req->index, req->sub, sdo_abort::kUnknownObject);
  OdEntry* e = od_.find(req->index, req->sub);
  if (!e) return sdo_abort(req->index, req->sub, sdo_abort::kNoSubIndex);

  SdoMessage reply;
  reply.index = req->index;
  reply.sub = req->sub;
  if (req->kind == SdoMessage::Kind::kUploadRequest) {
    if (e->access == Access::kWriteOnly)
      return sdo_abort(req->index, req->sub, sdo_abort::kWriteOnly);
    if (req->index == od::kStatusword) e->value = statusword();
    if (req->index == od::kPositionActual)
      e->value = static_cast<uint32_t>(plant_.position_counts());
    reply.kind = SdoMessage::Kind::kUploadResponse;
    reply.value = e->value;
    reply.size = e->size;
    send(EncodeSdo(options_.node_id, reply));
    return;
  }
  // Download.
  if (e->access == Access::kReadOnly || e->access == Access::kConst)
    return sdo_abort(req->index, req->sub, sdo_abort::kReadOnly);
  if (req->size != e->size) return sdo_abort(req->index, req->sub, sdo_abort::kLengthMismatch);
  if (const uint32_t code = check_write(req->index, req->sub, req->value); code != 0)
    return sdo_abort(req->index, req->sub, code);
  if (req->index == od::kControlword) {
    apply_controlword(static_cast<uint16_t>(req->value), now_);
  } else {
    e->value = req->value;
  }
  update_plant_command();
  reply.kind = SdoMessage::Kind::kDownloadResponse;
  send(EncodeSdo(options_.node_id, reply));
}

}  // namespace omninav::sim
