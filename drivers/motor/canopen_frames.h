// Encoding and decoding of the CANopen frames this project uses (NMT, SYNC, heartbeat, EMCY,
// expedited SDO). Decoders never trust their input: every length and command specifier is checked,
// and a frame that does not parse yields nullopt, never a crash or a partial value.
//
// Thread-safety: pure functions.
#pragma once

#include <linux/can.h>

#include <array>
#include <cstdint>
#include <optional>

#include "drivers/motor/cia402.h"

namespace omninav::motor {

inline uint16_t GetU16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | p[1] << 8);
}
inline uint32_t GetU32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 |
         static_cast<uint32_t>(p[2]) << 16 | static_cast<uint32_t>(p[3]) << 24;
}
inline int32_t GetI32(const uint8_t* p) {
  return static_cast<int32_t>(GetU32(p));
}
inline void PutU16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline void PutU32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}

can_frame EncodeNmt(NmtCommand command, uint8_t node_id);
can_frame EncodeSync();
can_frame EncodeHeartbeat(uint8_t node_id, NmtState state);
can_frame EncodeEmcy(uint8_t node_id, uint16_t error_code, uint8_t error_register,
                     const std::array<uint8_t, 5>& vendor = {});

struct Emcy {
  uint16_t error_code = 0;
  uint8_t error_register = 0;
};
std::optional<Emcy> DecodeEmcy(const can_frame& f);  // DLC must be 8

// Expedited SDO only (values of 1..4 bytes); segmented and block transfers are answered with an
// abort by the server and treated as failures by the client.
struct SdoMessage {
  enum class Kind : uint8_t {
    kDownloadRequest,   // client: write
    kDownloadResponse,  // server: write done
    kUploadRequest,     // client: read
    kUploadResponse,    // server: value
    kAbort,             // either side
  };
  Kind kind = Kind::kAbort;
  uint16_t index = 0;
  uint8_t sub = 0;
  uint32_t value = 0;  // data, or the abort code
  uint8_t size = 0;    // bytes of `value` (1..4); 0 = not indicated (upload response only)
};

// The frame for node `node_id` in the direction the message's kind implies.
can_frame EncodeSdo(uint8_t node_id, const SdoMessage& m);
// What a server (drive) receives: download/upload requests and aborts. nullopt if malformed or
// not expedited (the caller answers kBadCommand for a well-formed but unsupported specifier).
std::optional<SdoMessage> DecodeSdoRequest(const can_frame& f);
// What a client (master) receives: download/upload responses and aborts.
std::optional<SdoMessage> DecodeSdoResponse(const can_frame& f);

}  // namespace omninav::motor
