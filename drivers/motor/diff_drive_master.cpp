#include "drivers/motor/diff_drive_master.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <string>

#include "drivers/motor/canopen_frames.h"

namespace omninav::motor {
namespace {

constexpr const char* kLog = "motor";
// How many cycles the fault-reset bit is held high before the attempt is given up and retried.
constexpr int kFaultResetHoldCycles = 10;
// A drive that fell out of operational gets NMT start again at most this often.
constexpr Duration kNmtStartRepeat{std::chrono::milliseconds(100)};

bool InOperationalLink(DriveLink l) {
  return l == DriveLink::kOperational || l == DriveLink::kStarting;
}

std::string ReasonsText(uint32_t r) {
  static const std::pair<uint32_t, const char*> names[] = {
      {stop::kNotRunning, "not-running"},
      {stop::kDriveNotReady, "drive-not-ready"},
      {stop::kNotEnabled, "not-enabled"},
      {stop::kDriveFault, "drive-fault"},
      {stop::kDeadman, "deadman"},
      {stop::kBusOff, "bus-off"},
      {stop::kOdometryLoss, "odometry-loss"},
      {stop::kDriveLost, "drive-lost"}};
  std::string s;
  for (const auto& [bit, name] : names)
    if (r & bit) s += (s.empty() ? "" : ",") + std::string(name);
  return s.empty() ? "none" : s;
}

int32_t ToCounts(const WheelGeometry& g, double radps) {
  const double c = std::round(g.radps_to_counts_per_s(radps));
  if (c > 2147483647.0) return INT32_MAX;
  if (c < -2147483648.0) return INT32_MIN;
  return static_cast<int32_t>(c);
}

// What keeps one node from moving: its link, a fault, or not being enabled yet.
uint32_t LinkStopReasons(const DriveStatus& s) {
  if (s.link != DriveLink::kOperational)
    return s.link == DriveLink::kLost ? stop::kDriveLost : stop::kDriveNotReady;
  if (s.power == PowerState::kFault || s.power == PowerState::kFaultReactionActive)
    return stop::kDriveFault;
  if (s.power != PowerState::kOperationEnabled) return stop::kNotEnabled;
  return 0;
}

uint32_t ToCountsU(const WheelGeometry& g, double radps2) {
  const double c = std::round(g.radps_to_counts_per_s(std::abs(radps2)));
  return c > 4294967295.0 ? UINT32_MAX : static_cast<uint32_t>(c);
}

}  // namespace

const char* ToString(DriveLink link) {
  switch (link) {
    case DriveLink::kIdle:
      return "idle";
    case DriveLink::kWaitBoot:
      return "wait-boot";
    case DriveLink::kConfiguring:
      return "configuring";
    case DriveLink::kStarting:
      return "starting";
    case DriveLink::kOperational:
      return "operational";
    case DriveLink::kLost:
      return "lost";
  }
  return "?";
}

Status DiffDriveOptions::Validate() const {
  if (Status s = geometry.Validate(); !s.ok()) return s;
  auto node_ok = [](uint8_t n) { return n >= 1 && n <= 127; };
  if (!node_ok(master_node_id) || !node_ok(left_node_id) || !node_ok(right_node_id))
    return Status::Invalid("node ids must be 1..127");
  if (left_node_id == right_node_id || master_node_id == left_node_id ||
      master_node_id == right_node_id)
    return Status::Invalid("master, left and right node ids must differ");
  if (Status s = head.Validate(); !s.ok()) return s;
  if (head.present() && (head.node_id == master_node_id || head.node_id == left_node_id ||
                         head.node_id == right_node_id))
    return Status::Invalid("the head's node id must differ from the master's and the wheels'");
  if (cycle < std::chrono::milliseconds(1) || cycle > std::chrono::milliseconds(100))
    return Status::Invalid("cycle must be 1..100 ms");
  if (master_heartbeat <= Duration{0} ||
      master_heartbeat >= std::chrono::milliseconds(drive_consumer_timeout_ms))
    return Status::Invalid("master_heartbeat must be shorter than drive_consumer_timeout_ms");
  if (drive_heartbeat_ms == 0 ||
      drive_heartbeat_timeout <= std::chrono::milliseconds(drive_heartbeat_ms))
    return Status::Invalid("drive_heartbeat_timeout must exceed drive_heartbeat_ms (> 0)");
  if (!(max_wheel_speed_radps > 0) || !(accel_radps2 > 0) || !(decel_radps2 > 0) ||
      !(quick_stop_decel_radps2 > 0))
    return Status::Invalid("speeds and accelerations must be > 0");
  if (command_timeout <= Duration{0} || odometry_timeout <= cycle)
    return Status::Invalid("command_timeout must be > 0 and odometry_timeout > cycle");
  if (sdo_timeout <= Duration{0} || sdo_retries < 0 || tx_retries < 0)
    return Status::Invalid("sdo_timeout must be > 0, retries >= 0");
  return Status::Ok();
}

std::vector<can_filter> DiffDriveMaster::Filters(const DiffDriveOptions& o) {
  std::vector<can_filter> f;
  std::vector<uint8_t> nodes = {o.left_node_id, o.right_node_id};
  if (o.head.present()) nodes.push_back(o.head.node_id);
  for (uint8_t n : nodes)
    for (uint32_t base : {cob::kEmcy, cob::kTpdo1, cob::kTpdo2, cob::kSdoResponse, cob::kHeartbeat})
      f.push_back({base + n, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
  return f;
}

std::vector<SdoTransfer> DiffDriveMaster::ConfigurationFor(const DiffDriveOptions& o, uint8_t n) {
  const WheelGeometry& g = o.geometry;
  const bool head = o.head.present() && n == o.head.node_id;
  auto w = SdoWrite;
  std::vector<SdoTransfer> v;
  SdoTransfer device_type;
  device_type.write = false;
  device_type.index = od::kDeviceType;
  device_type.expect_mask = 0xFFFF;
  device_type.expect_value = kCia402Profile;
  v.push_back(device_type);
  if (head) {
    // Profile position: mode 1, 0x6081/0x6083/0x6084/0x6085, limits 0x607D, window 0x6067.
    for (const SdoTransfer& t : PanHeadAxis(o.head).ModeObjects()) v.push_back(t);
  } else {
    v.push_back(w(od::kModesOfOperation, 0, static_cast<uint8_t>(kModeProfileVelocity), 1));
    v.push_back(w(od::kProfileAcceleration, 0, ToCountsU(g, o.accel_radps2), 4));
    v.push_back(w(od::kProfileDeceleration, 0, ToCountsU(g, o.decel_radps2), 4));
    v.push_back(w(od::kQuickStopDeceleration, 0, ToCountsU(g, o.quick_stop_decel_radps2), 4));
    // Quick stop option 2: ramp down with 0x6085, then switch-on disabled.
    v.push_back(w(od::kQuickStopOptionCode, 0, 2, 2));
  }
  v.push_back(w(od::kProducerHeartbeat, 0, o.drive_heartbeat_ms, 2));
  v.push_back(w(od::kConsumerHeartbeat, 1,
                static_cast<uint32_t>(o.master_node_id) << 16 | o.drive_consumer_timeout_ms, 4));
  // Explicit PDO mappings: disable, clear, map, set the transmission type, enable.
  auto pdo = [&](uint16_t comm, uint16_t map, uint32_t cob_id, uint8_t type,
                 std::initializer_list<uint32_t> entries) {
    v.push_back(w(comm, 1, kPdoCobIdInvalid | cob_id, 4));
    v.push_back(w(map, 0, 0, 1));
    uint8_t sub = 1;
    for (uint32_t e : entries) v.push_back(w(map, sub++, e, 4));
    v.push_back(w(map, 0, static_cast<uint32_t>(entries.size()), 1));
    v.push_back(w(comm, 2, type, 1));
    v.push_back(w(comm, 1, cob_id, 4));
  };
  // Wheels: the target velocity takes effect at the next SYNC (type 1), both wheels together.
  // Head: the set-point handshake wants the controlword acted on at once (type 255).
  if (head)
    pdo(od::kRpdo1Comm, od::kRpdo1Map, cob::kRpdo1 + n, 255,
        {PdoMapEntry(od::kControlword, 0, 16), PdoMapEntry(od::kTargetPosition, 0, 32)});
  else
    pdo(od::kRpdo1Comm, od::kRpdo1Map, cob::kRpdo1 + n, 1,
        {PdoMapEntry(od::kControlword, 0, 16), PdoMapEntry(od::kTargetVelocity, 0, 32)});
  pdo(od::kTpdo1Comm, od::kTpdo1Map, cob::kTpdo1 + n, 1,
      {PdoMapEntry(od::kStatusword, 0, 16), PdoMapEntry(od::kModesOfOperationDisplay, 0, 8)});
  pdo(od::kTpdo2Comm, od::kTpdo2Map, cob::kTpdo2 + n, 1,
      {PdoMapEntry(od::kPositionActual, 0, 32), PdoMapEntry(od::kVelocityActual, 0, 32)});
  // The PDOs we do not use are switched off, whatever the vendor's defaults were.
  for (uint16_t i = 1; i < 4; ++i)
    v.push_back(w(static_cast<uint16_t>(od::kRpdo1Comm + i), 1,
                  kPdoCobIdInvalid | (cob::kRpdo1 + 0x100u * i + n), 4));
  for (uint16_t i = 2; i < 4; ++i)
    v.push_back(w(static_cast<uint16_t>(od::kTpdo1Comm + i), 1,
                  kPdoCobIdInvalid | (cob::kTpdo1 + 0x100u * i + n), 4));
  return v;
}

DiffDriveMaster::DiffDriveMaster(can::CanBus& bus, const DiffDriveOptions& options)
    : bus_(bus),
      options_(options),
      drives_{Drive{{},
                    options.geometry.invert_left,
                    SdoClient(options.left_node_id, options.sdo_timeout, options.sdo_retries)},
              Drive{{},
                    options.geometry.invert_right,
                    SdoClient(options.right_node_id, options.sdo_timeout, options.sdo_retries)}},
      head_{{}, false, SdoClient(options.head.node_id, options.sdo_timeout, options.sdo_retries)},
      head_axis_(options.head),
      odometry_(options.geometry) {
  drives_[0].s.node_id = options.left_node_id;
  drives_[1].s.node_id = options.right_node_id;
  head_.s.node_id = options.head.node_id;
}

Status DiffDriveMaster::start() {
  if (Status s = options_.Validate(); !s.ok()) return s;
  if (started_) return Status(EALREADY, "CiA 402 master already started");
  started_ = true;
  phase_ = MasterPhase::kRunning;
  OMNI_INFO(kLog, "CiA 402 master %u: drives %u (left) and %u (right), cycle %.1f ms",
            options_.master_node_id, options_.left_node_id, options_.right_node_id,
            ToMillis(options_.cycle));
  return Status::Ok();
}

DiffDriveMaster::Drive* DiffDriveMaster::find(uint8_t node) {
  for (Drive& d : drives_)
    if (d.s.node_id == node) return &d;
  if (has_head() && head_.s.node_id == node) return &head_;
  return nullptr;
}

void DiffDriveMaster::send(const can_frame& f) {
  int rc = 0;
  for (int attempt = 0; attempt <= options_.tx_retries; ++attempt) {
    rc = bus_.send(f);
    if (rc != -ENOBUFS) break;
  }
  if (rc == 0) return;
  ++counters_.tx_errors;
  if (log_tx_error_.first())
    OMNI_WARN(kLog, "CAN send of 0x%03X failed: %s (counted from now on)", f.can_id & CAN_SFF_MASK,
              std::strerror(-rc));
}

void DiffDriveMaster::set_wheel_velocities(double left_radps, double right_radps, Timestamp now) {
  auto clean = [&](double v) {
    if (!std::isfinite(v)) {
      ++counters_.bad_command;
      if (log_bad_command_.first())
        OMNI_WARN(kLog, "non-finite wheel velocity command replaced by zero (counted)");
      return 0.0;
    }
    return std::clamp(v, -options_.max_wheel_speed_radps, options_.max_wheel_speed_radps);
  };
  drives_[0].command_radps = clean(left_radps);
  drives_[1].command_radps = clean(right_radps);
  have_command_ = true;
  command_time_ = now;
}

void DiffDriveMaster::set_pan_target(double pan_rad, Timestamp now) {
  if (!head_axis_.command(pan_rad, now)) {
    ++counters_.bad_command;
    if (log_bad_command_.first())
      OMNI_WARN(kLog, "non-finite pan command ignored (counted from now on)");
  }
}

void DiffDriveMaster::rebase(Drive& d) {
  if (&d == &drives_[0])
    odometry_.rebase_left();
  else if (&d == &drives_[1])
    odometry_.rebase_right();
  else
    head_axis_.reset_handshake();
}

void DiffDriveMaster::lose_drive(Drive& d, Timestamp now, const char* why) {
  OMNI_WARN(kLog, "drive %u: %s; reset in %.0f ms", d.s.node_id, why,
            ToMillis(options_.retry_holdoff));
  d.s.link = DriveLink::kLost;
  d.deadline = now + options_.retry_holdoff;
  d.sdo.cancel();
  d.s.power = PowerState::kUnknown;
  d.tpdo1_seen = false;
  d.tpdo2_pending_check = false;
  rebase(d);
}

void DiffDriveMaster::begin_configuration(Drive& d, Timestamp now) {
  d.s.link = DriveLink::kConfiguring;
  d.s.nmt = NmtState::kPreOperational;
  d.s.power = PowerState::kUnknown;
  d.tpdo1_seen = false;
  d.tpdo2_pending_check = false;
  d.fault_reset_cycles = 0;
  d.sdo.begin(ConfigurationFor(options_, d.s.node_id));
  pump_sdo(d, now);
}

void DiffDriveMaster::pump_sdo(Drive& d, Timestamp now) {
  if (d.s.link != DriveLink::kConfiguring) return;
  if (auto f = d.sdo.poll(now)) send(*f);
  switch (d.sdo.progress()) {
    case SdoClient::Progress::kDone:
      ++d.s.configurations;
      OMNI_INFO(kLog, "drive %u configured (%zu SDO transfers); NMT start", d.s.node_id,
                d.sdo.total());
      send(EncodeNmt(NmtCommand::kStart, d.s.node_id));
      d.last_nmt_start = now;
      d.s.link = DriveLink::kStarting;
      d.deadline = now + options_.start_timeout;
      d.s.last_heartbeat = now;  // monitoring starts with the configured producer
      break;
    case SdoClient::Progress::kFailed: {
      ++d.s.config_failures;
      d.s.last_sdo_abort = d.sdo.failure_code();
      const SdoTransfer* t = d.sdo.failed_transfer();
      OMNI_ERR(kLog, "drive %u: SDO %s 0x%04X:%02X failed with 0x%08X", d.s.node_id,
               t && t->write ? "write" : "read", t ? t->index : 0, t ? t->sub : 0,
               d.sdo.failure_code());
      lose_drive(d, now, "configuration failed");
      break;
    }
    default:
      break;
  }
}

void DiffDriveMaster::step_drive(Drive& d, Timestamp now) {
  switch (d.s.link) {
    case DriveLink::kIdle:
      if (now < d.deadline) break;
      send(EncodeNmt(NmtCommand::kResetNode, d.s.node_id));
      d.s.link = DriveLink::kWaitBoot;
      d.deadline = now + options_.boot_timeout;
      d.s.nmt = NmtState::kUnknown;
      d.s.power = PowerState::kUnknown;
      break;
    case DriveLink::kWaitBoot:
      if (now >= d.deadline) {
        OMNI_WARN(kLog, "drive %u: no boot-up after NMT reset; resetting again", d.s.node_id);
        d.s.link = DriveLink::kIdle;
        d.deadline = now;
      }
      break;
    case DriveLink::kConfiguring:
      pump_sdo(d, now);
      break;
    case DriveLink::kStarting:
      if (d.s.nmt == NmtState::kOperational || d.tpdo1_seen) {
        d.s.link = DriveLink::kOperational;
        d.s.nmt = NmtState::kOperational;
        OMNI_INFO(kLog, "drive %u operational", d.s.node_id);
      } else if (now >= d.deadline) {
        lose_drive(d, now, "did not become operational after NMT start");
      }
      break;
    case DriveLink::kOperational:
      if (d.s.nmt != NmtState::kOperational && now - d.last_nmt_start >= kNmtStartRepeat) {
        OMNI_NOTICE(kLog, "drive %u left operational (%s); NMT start again", d.s.node_id,
                    ToString(d.s.nmt));
        send(EncodeNmt(NmtCommand::kStart, d.s.node_id));
        d.last_nmt_start = now;
      }
      break;
    case DriveLink::kLost:
      if (now >= d.deadline) {
        d.s.link = DriveLink::kIdle;
        d.deadline = now;
      }
      break;
  }
  if (InOperationalLink(d.s.link) && now - d.s.last_heartbeat > options_.drive_heartbeat_timeout) {
    ++d.s.heartbeat_losses;
    lose_drive(d, now, "heartbeat timed out");
  }
}

uint16_t DiffDriveMaster::ladder(Drive& d, Timestamp now) {
  const bool want = phase_ == MasterPhase::kRunning;
  switch (d.s.power) {
    case PowerState::kFault:
      if (d.fault_reset_cycles > 0) {
        if (--d.fault_reset_cycles == 0) {
          d.fault_since = now;  // the fault persists: try again after the hold-off
          return cw::kDisableVoltage;
        }
        return cw::kFaultReset;
      }
      if (want && now - d.fault_since >= options_.fault_reset_holdoff &&
          d.s.controlword == cw::kDisableVoltage) {
        d.fault_reset_cycles = kFaultResetHoldCycles;
        ++d.s.fault_resets;
        OMNI_NOTICE(kLog, "drive %u: fault reset", d.s.node_id);
        return cw::kFaultReset;
      }
      return cw::kDisableVoltage;
    case PowerState::kSwitchOnDisabled:
      return want ? cw::kShutdown : cw::kDisableVoltage;
    case PowerState::kReadyToSwitchOn:
      return want ? cw::kSwitchOn : cw::kDisableVoltage;
    case PowerState::kSwitchedOn:
      return want ? cw::kEnableOperation : cw::kDisableVoltage;
    case PowerState::kOperationEnabled:
      return want ? cw::kEnableOperation : cw::kQuickStop;
    case PowerState::kQuickStopActive:
      // Shutting down: let the quick stop ramp finish. Running: back to switch-on disabled, then
      // up the ladder again.
      return want ? cw::kDisableVoltage : cw::kQuickStop;
    case PowerState::kFaultReactionActive:
    case PowerState::kNotReadyToSwitchOn:
    case PowerState::kUnknown:
      return cw::kDisableVoltage;
  }
  return cw::kDisableVoltage;
}

uint32_t DiffDriveMaster::compute_stop_reasons(Timestamp now) const {
  uint32_t r = 0;
  if (phase_ != MasterPhase::kRunning) r |= stop::kNotRunning;
  for (const Drive& d : drives_) r |= LinkStopReasons(d.s);
  if (bus_off_) r |= stop::kBusOff;
  if (!have_command_ || now - command_time_ > options_.command_timeout) r |= stop::kDeadman;
  if (odometry_seq_ == 0 || now - last_odometry_ > options_.odometry_timeout)
    r |= stop::kOdometryLoss;
  return r;
}

void DiffDriveMaster::send_rpdos(Timestamp now) {
  const uint32_t reasons = compute_stop_reasons(now);
  if (reasons != last_stop_reasons_) {
    if (reasons == 0)
      OMNI_INFO(kLog, "motion allowed");
    else
      OMNI_INFO(kLog, "wheels held at zero: %s", ReasonsText(reasons).c_str());
    last_stop_reasons_ = reasons;
  }
  for (Drive& d : drives_) {
    if (d.s.link != DriveLink::kOperational) continue;
    const uint16_t control = ladder(d, now);
    const double radps = reasons == 0 ? (d.inverted ? -d.command_radps : d.command_radps) : 0.0;
    const int32_t target = ToCounts(options_.geometry, radps);
    send_rpdo1(d, control, target);
    d.s.target_velocity = target;
  }
  if (has_head()) send_head_rpdo(now, /*at_sync=*/true);
}

uint32_t DiffDriveMaster::head_stop_reasons(Timestamp now) const {
  uint32_t r = head_axis_.own_stop_reasons(now) | LinkStopReasons(head_.s);
  if (phase_ != MasterPhase::kRunning) r |= stop::kNotRunning;
  if (bus_off_) r |= stop::kBusOff;
  return r;
}

void DiffDriveMaster::send_head_rpdo(Timestamp now, bool at_sync) {
  Drive& d = head_;
  if (d.s.link != DriveLink::kOperational) return;
  // Between SYNCs only the handshake of an enabled head moves; the ladder runs at SYNC, one hop
  // per cycle.
  if (!at_sync && (d.s.power != PowerState::kOperationEnabled ||
                   (d.s.controlword & cw::kEnableOperation) != cw::kEnableOperation))
    return;
  uint16_t control = at_sync ? ladder(d, now) : cw::kEnableOperation;
  int32_t target = d.s.target_position;
  if (control == cw::kEnableOperation && d.s.power == PowerState::kOperationEnabled) {
    const uint32_t reasons = head_stop_reasons(now) & ~stop::kNotEnabled;
    control |= head_axis_.setpoint_bits(now, reasons == 0, &target);
  } else {
    head_axis_.reset_handshake();  // a drive not enabled holds no set-point of ours
  }
  send_rpdo1(d, control, target);
  d.s.target_position = target;
}

void DiffDriveMaster::send_rpdo1(Drive& d, uint16_t control, int32_t value) {
  can_frame f{};
  f.can_id = cob::kRpdo1 + d.s.node_id;
  f.len = 6;
  PutU16(f.data, control);
  PutU32(f.data + 2, static_cast<uint32_t>(value));
  send(f);
  ++counters_.rpdo_sent;
  d.s.controlword = control;
}

void DiffDriveMaster::step(Timestamp now) {
  now_ = now;
  if (phase_ == MasterPhase::kIdle || phase_ == MasterPhase::kShutDown) return;
  if (counters_.sync_sent == 0 && counters_.heartbeats_sent == 0) {
    next_sync_ = now;
    next_heartbeat_ = now;
  }
  for_each_node([&](Drive& d) { step_drive(d, now); });

  if (now >= next_sync_) {
    for (Drive& d : drives_) {
      if (!d.tpdo2_pending_check) continue;
      ++counters_.odometry_frames_expected;
      if (d.tpdo2_seq != sync_seq_) ++counters_.odometry_frames_lost;
    }
    send(EncodeSync());
    ++counters_.sync_sent;
    ++sync_seq_;
    sync_time_ = now;
    for (Drive& d : drives_) d.tpdo2_pending_check = d.s.link == DriveLink::kOperational;
    next_sync_ += options_.cycle;
    if (next_sync_ <= now) next_sync_ = now + options_.cycle;  // overran: no burst of SYNCs
    send_rpdos(now);
  }
  if (now >= next_heartbeat_) {
    send(EncodeHeartbeat(options_.master_node_id, NmtState::kOperational));
    ++counters_.heartbeats_sent;
    next_heartbeat_ += options_.master_heartbeat;
    if (next_heartbeat_ <= now) next_heartbeat_ = now + options_.master_heartbeat;
  }

  if (phase_ == MasterPhase::kShuttingDown) {
    bool all_off = true;
    for_each_node([&](const Drive& d) {
      if (d.s.link != DriveLink::kOperational) return;
      const PowerState p = d.s.power;
      if (p != PowerState::kSwitchOnDisabled && p != PowerState::kNotReadyToSwitchOn &&
          p != PowerState::kFault && p != PowerState::kUnknown)
        all_off = false;
    });
    const bool timed_out = now - shutdown_started_ >= options_.shutdown_timeout;
    if (all_off || timed_out) {
      if (timed_out && !all_off) OMNI_WARN(kLog, "shutdown: drives did not confirm the stop");
      for_each_node([&](Drive& d) {
        if (d.s.link == DriveLink::kOperational) {
          // Disable voltage explicitly, then leave operational: PDOs stop, the drives' heartbeat
          // consumers no longer matter.
          can_frame f{};
          f.can_id = cob::kRpdo1 + d.s.node_id;
          f.len = 6;
          send(f);
        }
        send(EncodeNmt(NmtCommand::kEnterPreOperational, d.s.node_id));
        d.s.link = DriveLink::kIdle;
      });
      phase_ = MasterPhase::kShutDown;
      OMNI_INFO(kLog, "CiA 402 master shut down");
    }
  }
}

void DiffDriveMaster::shutdown(Timestamp now) {
  if (phase_ == MasterPhase::kShutDown || phase_ == MasterPhase::kShuttingDown) return;
  if (phase_ == MasterPhase::kIdle) {
    phase_ = MasterPhase::kShutDown;
    return;
  }
  OMNI_INFO(kLog, "shutdown: quick stop and disable");
  phase_ = MasterPhase::kShuttingDown;
  shutdown_started_ = now;
}

Timestamp DiffDriveMaster::next_deadline() const {
  if (phase_ == MasterPhase::kIdle || phase_ == MasterPhase::kShutDown)
    return now_ + options_.cycle;
  if (counters_.sync_sent == 0) return now_;
  return std::min(next_sync_, next_heartbeat_);
}

int DiffDriveMaster::process_bus() {
  int n = 0;
  can::CanFrameEvent ev;
  while (bus_.receive(&ev) == 1) {
    on_frame(ev);
    ++n;
  }
  return n;
}

void DiffDriveMaster::on_error(const can::CanFrameEvent& ev) {
  const can::CanErrorInfo e = can::DecodeError(ev.frame);
  if (e.bus_off) {
    ++counters_.bus_off_events;
    if (!bus_off_) OMNI_ERR(kLog, "CAN bus-off: wheels held at zero until the bus recovers");
    bus_off_ = true;
    bus_off_since_ = ev.timestamp;
  } else if (e.error_passive || e.error_warning) {
    ++counters_.error_passive_events;
    if (log_error_passive_.first())
      OMNI_WARN(kLog, "CAN controller error-passive/warning (counted from now on)");
  } else if (!e.restarted) {
    ++counters_.other_error_events;
  }
  if (e.restarted && bus_off_) bus_off_since_ = ev.timestamp;  // the hold-off runs from restart
}

void DiffDriveMaster::on_frame(const can::CanFrameEvent& ev) {
  if (ev.is_error()) {
    on_error(ev);
    return;
  }
  ++counters_.frames_received;
  if (ev.is_rtr() || ev.is_extended()) {
    ++counters_.bad_frame_format;
    if (log_bad_format_.first())
      OMNI_WARN(kLog, "ignoring RTR/extended frame 0x%08X (counted from now on)", ev.frame.can_id);
    return;
  }
  if (ev.frame.len > CAN_MAX_DLEN) {
    ++counters_.bad_dlc;
    return;
  }
  // Clean traffic after the hold-off ends a bus-off.
  if (bus_off_ && ev.timestamp - bus_off_since_ >= options_.bus_off_holdoff) {
    bus_off_ = false;
    OMNI_NOTICE(kLog, "CAN bus recovered from bus-off");
  }
  const uint32_t id = ev.id();
  const uint32_t function = id & cob::kFunctionMask;
  const uint8_t node = static_cast<uint8_t>(id & cob::kNodeMask);
  Drive* d = (phase_ == MasterPhase::kIdle) ? nullptr : find(node);
  const bool known_function = function == cob::kHeartbeat || function == cob::kTpdo1 ||
                              function == cob::kTpdo2 || function == cob::kEmcy ||
                              function == cob::kSdoResponse;
  if (!d || !known_function || node == 0) {
    if (phase_ == MasterPhase::kIdle && find(node) && known_function) return;  // not started yet
    ++counters_.bad_unknown_id;
    if (log_unknown_id_.first())
      OMNI_WARN(kLog, "ignoring frame with unexpected id 0x%03X (counted from now on)", id);
    return;
  }
  switch (function) {
    case cob::kHeartbeat:
      on_heartbeat(*d, ev);
      break;
    case cob::kTpdo1:
      on_tpdo1(*d, ev);
      break;
    case cob::kTpdo2:
      on_tpdo2(*d, ev);
      break;
    case cob::kEmcy:
      on_emcy(*d, ev);
      break;
    case cob::kSdoResponse:
      on_sdo(*d, ev);
      break;
    default:
      break;
  }
}

namespace {
bool CheckDlc(const can::CanFrameEvent& ev, uint8_t want, uint64_t* counter, LogCounter* log) {
  if (ev.frame.len == want) return true;
  ++*counter;
  if (log->first())
    OMNI_WARN("motor", "ignoring frame 0x%03X with DLC %u (want %u; counted from now on)", ev.id(),
              ev.frame.len, want);
  return false;
}
}  // namespace

void DiffDriveMaster::on_heartbeat(Drive& d, const can::CanFrameEvent& ev) {
  if (!CheckDlc(ev, 1, &counters_.bad_dlc, &log_bad_dlc_)) return;
  const uint8_t b = ev.frame.data[0] & 0x7F;  // bit 7 is the (unused) toggle bit
  switch (b) {
    case static_cast<uint8_t>(NmtState::kBootUp): {
      ++d.s.boot_ups;
      d.s.last_heartbeat = ev.timestamp;
      const DriveLink was = d.s.link;
      if (was == DriveLink::kConfiguring || was == DriveLink::kStarting ||
          was == DriveLink::kOperational) {
        OMNI_WARN(kLog, "drive %u rebooted (boot-up while %s): reconfiguring", d.s.node_id,
                  ToString(was));
        rebase(d);
      }
      if (&d == &head_) head_axis_.reset_handshake();
      if (phase_ == MasterPhase::kRunning) begin_configuration(d, ev.timestamp);
      return;
    }
    case static_cast<uint8_t>(NmtState::kStopped):
    case static_cast<uint8_t>(NmtState::kOperational):
    case static_cast<uint8_t>(NmtState::kPreOperational):
      d.s.nmt = static_cast<NmtState>(b);
      d.s.last_heartbeat = ev.timestamp;
      return;
    default:
      ++counters_.bad_heartbeat;
      if (log_bad_heartbeat_.first())
        OMNI_WARN(kLog, "drive %u: heartbeat with unknown state 0x%02X (counted from now on)",
                  d.s.node_id, b);
      return;
  }
}

void DiffDriveMaster::on_tpdo1(Drive& d, const can::CanFrameEvent& ev) {
  if (!CheckDlc(ev, 3, &counters_.bad_dlc, &log_bad_dlc_)) return;
  if (!InOperationalLink(d.s.link)) return;  // a PDO from before our configuration
  const uint16_t sw = GetU16(ev.frame.data);
  const PowerState before = d.s.power;
  d.s.statusword = sw;
  d.s.mode_display = static_cast<int8_t>(ev.frame.data[2]);
  d.s.power = DecodeStatusword(sw);
  d.tpdo1_seen = true;
  if (d.s.power == PowerState::kFault && before != PowerState::kFault) {
    ++d.s.faults;
    d.fault_since = ev.timestamp;
    d.fault_reset_cycles = 0;
    OMNI_WARN(kLog, "drive %u in fault (statusword 0x%04X, last EMCY 0x%04X)", d.s.node_id, sw,
              d.s.last_emcy_code);
  } else if (d.s.power != PowerState::kFault) {
    d.fault_reset_cycles = 0;
  }
  if (&d == &head_) {
    // The handshake moves on the statusword: answer an acknowledge (or its clearing) at once
    // rather than at the next SYNC, so a set-point takes one cycle, not two.
    const uint16_t before_sw = head_sw_seen_;
    head_sw_seen_ = sw;
    head_axis_.on_statusword(sw);
    if (phase_ == MasterPhase::kRunning && ((before_sw ^ sw) & sw::kSetpointAcknowledge))
      send_head_rpdo(ev.timestamp, /*at_sync=*/false);
  }
}

void DiffDriveMaster::on_tpdo2(Drive& d, const can::CanFrameEvent& ev) {
  if (!CheckDlc(ev, 8, &counters_.bad_dlc, &log_bad_dlc_)) return;
  if (!InOperationalLink(d.s.link)) return;
  d.s.position = GetI32(ev.frame.data);
  d.s.velocity = GetI32(ev.frame.data + 4);
  if (&d == &head_) {
    head_axis_.on_feedback(d.s.position, d.s.velocity, sync_time_);
    return;
  }
  d.tpdo2_seq = sync_seq_;
  maybe_update_odometry();
}

void DiffDriveMaster::maybe_update_odometry() {
  if (sync_seq_ == odometry_seq_) return;
  for (const Drive& d : drives_)
    if (d.s.link != DriveLink::kOperational || d.tpdo2_seq != sync_seq_) return;
  odometry_.update(sync_time_, drives_[0].s.position, drives_[1].s.position);
  odometry_seq_ = sync_seq_;
  last_odometry_ = sync_time_;
  ++counters_.odometry_updates;
}

void DiffDriveMaster::on_emcy(Drive& d, const can::CanFrameEvent& ev) {
  const auto e = DecodeEmcy(ev.frame);
  if (!e) {
    CheckDlc(ev, 8, &counters_.bad_dlc, &log_bad_dlc_);
    return;
  }
  ++counters_.emcy_received;
  // A flood of the same code is one line; a new code is worth a line, up to a bound.
  if (e->error_code != d.s.last_emcy_code && log_emcy_.count() < 8) {
    log_emcy_.first();
    OMNI_NOTICE(kLog, "drive %u EMCY 0x%04X (error register 0x%02X)", d.s.node_id, e->error_code,
                e->error_register);
  }
  d.s.last_emcy_code = e->error_code;
}

void DiffDriveMaster::on_sdo(Drive& d, const can::CanFrameEvent& ev) {
  const auto m = DecodeSdoResponse(ev.frame);
  switch (d.sdo.on_response(m)) {
    case SdoClient::Reply::kAccepted:
      pump_sdo(d, ev.timestamp);
      return;
    case SdoClient::Reply::kGarbage:
      ++counters_.bad_sdo;
      if (log_bad_sdo_.first())
        OMNI_WARN(kLog, "drive %u: garbage SDO reply ignored (counted from now on)", d.s.node_id);
      return;
    case SdoClient::Reply::kUnexpected:
      ++counters_.unexpected_sdo;
      if (log_unexpected_sdo_.first())
        OMNI_WARN(kLog, "drive %u: SDO reply nobody asked for ignored (counted from now on)",
                  d.s.node_id);
      return;
  }
}

MotorState DiffDriveMaster::state() const {
  MotorState s;
  s.stamp = now_;
  s.phase = phase_;
  s.stop_reasons = compute_stop_reasons(now_);
  s.motion_allowed = s.stop_reasons == 0;
  s.bus_off = bus_off_;
  s.drives[0] = drives_[0].s;
  s.drives[1] = drives_[1].s;
  s.counters = counters_;
  if (has_head()) {
    s.head_drive = head_.s;
    s.head = head_state();
  }
  return s;
}

PanHeadState DiffDriveMaster::head_state() const {
  PanHeadState h;
  if (!has_head()) return h;
  head_axis_.fill(&h, now_);
  h.stop_reasons = head_stop_reasons(now_);
  h.motion_allowed = h.stop_reasons == 0;
  return h;
}

}  // namespace omninav::motor
