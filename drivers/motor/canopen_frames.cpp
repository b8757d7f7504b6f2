#include "drivers/motor/canopen_frames.h"

namespace omninav::motor {
namespace {

can_frame Frame(uint32_t id, uint8_t len) {
  can_frame f{};
  f.can_id = id;
  f.len = len;
  return f;
}

// The command byte of an expedited transfer with `size` bytes (1..4) indicated.
uint8_t ExpeditedBits(uint8_t size) {
  return static_cast<uint8_t>(((4 - size) & 3) << 2 | 0x02 | 0x01);
}

}  // namespace

const char* ToString(PowerState s) {
  switch (s) {
    case PowerState::kUnknown:
      return "unknown";
    case PowerState::kNotReadyToSwitchOn:
      return "not-ready-to-switch-on";
    case PowerState::kSwitchOnDisabled:
      return "switch-on-disabled";
    case PowerState::kReadyToSwitchOn:
      return "ready-to-switch-on";
    case PowerState::kSwitchedOn:
      return "switched-on";
    case PowerState::kOperationEnabled:
      return "operation-enabled";
    case PowerState::kQuickStopActive:
      return "quick-stop-active";
    case PowerState::kFaultReactionActive:
      return "fault-reaction-active";
    case PowerState::kFault:
      return "fault";
  }
  return "?";
}

const char* ToString(NmtState s) {
  switch (s) {
    case NmtState::kBootUp:
      return "boot-up";
    case NmtState::kStopped:
      return "stopped";
    case NmtState::kOperational:
      return "operational";
    case NmtState::kPreOperational:
      return "pre-operational";
    case NmtState::kUnknown:
      return "unknown";
  }
  return "?";
}

can_frame EncodeNmt(NmtCommand command, uint8_t node_id) {
  can_frame f = Frame(cob::kNmt, 2);
  f.data[0] = static_cast<uint8_t>(command);
  f.data[1] = node_id;
  return f;
}

can_frame EncodeSync() {
  return Frame(cob::kSync, 0);
}

can_frame EncodeHeartbeat(uint8_t node_id, NmtState state) {
  can_frame f = Frame(cob::kHeartbeat + node_id, 1);
  f.data[0] = static_cast<uint8_t>(state);
  return f;
}

can_frame EncodeEmcy(uint8_t node_id, uint16_t error_code, uint8_t error_register,
                     const std::array<uint8_t, 5>& vendor) {
  can_frame f = Frame(cob::kEmcy + node_id, 8);
  PutU16(f.data, error_code);
  f.data[2] = error_register;
  for (size_t i = 0; i < vendor.size(); ++i) f.data[3 + i] = vendor[i];
  return f;
}

std::optional<Emcy> DecodeEmcy(const can_frame& f) {
  if (f.len != 8) return std::nullopt;
  return Emcy{GetU16(f.data), f.data[2]};
}

can_frame EncodeSdo(uint8_t node_id, const SdoMessage& m) {
  const bool from_server =
      m.kind == SdoMessage::Kind::kDownloadResponse || m.kind == SdoMessage::Kind::kUploadResponse;
  can_frame f = Frame((from_server ? cob::kSdoResponse : cob::kSdoRequest) + node_id, 8);
  PutU16(f.data + 1, m.index);
  f.data[3] = m.sub;
  const uint8_t size = (m.size >= 1 && m.size <= 4) ? m.size : 4;
  switch (m.kind) {
    case SdoMessage::Kind::kDownloadRequest:
      f.data[0] = static_cast<uint8_t>(0x20 | ExpeditedBits(size));
      PutU32(f.data + 4, m.value);
      break;
    case SdoMessage::Kind::kDownloadResponse:
      f.data[0] = 0x60;
      break;
    case SdoMessage::Kind::kUploadRequest:
      f.data[0] = 0x40;
      break;
    case SdoMessage::Kind::kUploadResponse:
      f.data[0] = static_cast<uint8_t>(0x40 | ExpeditedBits(size));
      PutU32(f.data + 4, m.value);
      break;
    case SdoMessage::Kind::kAbort:
      f.data[0] = 0x80;
      PutU32(f.data + 4, m.value);
      break;
  }
  // Unused data bytes of a shorter value stay zero (CiA 301 says "undefined").
  if (m.kind == SdoMessage::Kind::kDownloadRequest || m.kind == SdoMessage::Kind::kUploadResponse)
    for (uint8_t i = size; i < 4; ++i) f.data[4 + i] = 0;
  return f;
}

namespace {

SdoMessage Mux(const can_frame& f, SdoMessage::Kind kind) {
  SdoMessage m;
  m.kind = kind;
  m.index = GetU16(f.data + 1);
  m.sub = f.data[3];
  return m;
}

// Value and size of an expedited transfer (bit 1 set); nullopt for segmented initiates.
bool ExpeditedValue(const can_frame& f, SdoMessage* m, bool size_required) {
  const uint8_t c = f.data[0];
  if (!(c & 0x02)) return false;  // segmented: not supported
  if (c & 0x01) {
    m->size = static_cast<uint8_t>(4 - ((c >> 2) & 3));
  } else {
    if (size_required) return false;
    m->size = 0;
  }
  uint32_t v = GetU32(f.data + 4);
  if (m->size && m->size < 4) v &= (1u << (8 * m->size)) - 1;
  m->value = v;
  return true;
}

}  // namespace

std::optional<SdoMessage> DecodeSdoRequest(const can_frame& f) {
  if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) || f.len != 8) return std::nullopt;
  const uint8_t ccs = f.data[0] >> 5;
  if (ccs == 1) {  // initiate download
    SdoMessage m = Mux(f, SdoMessage::Kind::kDownloadRequest);
    if (!ExpeditedValue(f, &m, /*size_required=*/false)) return std::nullopt;
    if (m.size == 0) m.size = 4;
    return m;
  }
  if (ccs == 2) {
    if (f.data[0] & 0x1F) return std::nullopt;  // reserved bits must be zero
    return Mux(f, SdoMessage::Kind::kUploadRequest);
  }
  if (ccs == 4) {
    SdoMessage m = Mux(f, SdoMessage::Kind::kAbort);
    m.value = GetU32(f.data + 4);
    return m;
  }
  return std::nullopt;
}

std::optional<SdoMessage> DecodeSdoResponse(const can_frame& f) {
  if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) || f.len != 8) return std::nullopt;
  const uint8_t scs = f.data[0] >> 5;
  if (scs == 3) {
    if (f.data[0] & 0x1F) return std::nullopt;
    return Mux(f, SdoMessage::Kind::kDownloadResponse);
  }
  if (scs == 2) {
    SdoMessage m = Mux(f, SdoMessage::Kind::kUploadResponse);
    if (!ExpeditedValue(f, &m, /*size_required=*/false)) return std::nullopt;
    return m;
  }
  if (scs == 4) {
    SdoMessage m = Mux(f, SdoMessage::Kind::kAbort);
    m.value = GetU32(f.data + 4);
    return m;
  }
  return std::nullopt;
}

}  // namespace omninav::motor
