// CANopen (CiA 301) and drive profile (CiA 402) constants shared by the master and the simulated
// drive: COB-IDs, NMT commands and states, the power state machine's statusword decoding and
// controlword commands, object indices and SDO abort / EMCY codes. See
// shared/design/cia402.md for the frame set this project uses.
//
// Thread-safety: constants and pure functions.
#pragma once

#include <cstdint>

namespace omninav::motor {

// COB-ID bases (function code << 7); add the node-id (1..127).
namespace cob {
inline constexpr uint32_t kNmt = 0x000;
inline constexpr uint32_t kSync = 0x080;
inline constexpr uint32_t kEmcy = 0x080;
inline constexpr uint32_t kTpdo1 = 0x180;
inline constexpr uint32_t kRpdo1 = 0x200;
inline constexpr uint32_t kTpdo2 = 0x280;
inline constexpr uint32_t kRpdo2 = 0x300;
inline constexpr uint32_t kSdoResponse = 0x580;  // server (drive) -> client (master)
inline constexpr uint32_t kSdoRequest = 0x600;   // client -> server
inline constexpr uint32_t kHeartbeat = 0x700;
inline constexpr uint32_t kFunctionMask = 0x780;
inline constexpr uint32_t kNodeMask = 0x07F;
}  // namespace cob

enum class NmtCommand : uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};

// As carried in the heartbeat byte.
enum class NmtState : uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
  kUnknown = 0xFF,  // not part of the protocol: "not heard yet"
};

enum class PowerState : uint8_t {
  kUnknown,
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
};

// The statusword tests of CiA 402 (masks 0x4F / 0x6F).
constexpr PowerState DecodeStatusword(uint16_t sw) {
  if ((sw & 0x4F) == 0x00) return PowerState::kNotReadyToSwitchOn;
  if ((sw & 0x4F) == 0x40) return PowerState::kSwitchOnDisabled;
  if ((sw & 0x6F) == 0x21) return PowerState::kReadyToSwitchOn;
  if ((sw & 0x6F) == 0x23) return PowerState::kSwitchedOn;
  if ((sw & 0x6F) == 0x27) return PowerState::kOperationEnabled;
  if ((sw & 0x6F) == 0x07) return PowerState::kQuickStopActive;
  if ((sw & 0x4F) == 0x0F) return PowerState::kFaultReactionActive;
  if ((sw & 0x4F) == 0x08) return PowerState::kFault;
  return PowerState::kUnknown;
}

// Statusword bits.
namespace sw {
inline constexpr uint16_t kVoltageEnabled = 1u << 4;
inline constexpr uint16_t kQuickStopOff = 1u << 5;  // 1 = quick stop NOT active
inline constexpr uint16_t kWarning = 1u << 7;
inline constexpr uint16_t kRemote = 1u << 9;
inline constexpr uint16_t kTargetReached = 1u << 10;
inline constexpr uint16_t kInternalLimit = 1u << 11;        // e.g. target beyond 0x607D
inline constexpr uint16_t kSpeedZero = 1u << 12;            // profile velocity mode
inline constexpr uint16_t kSetpointAcknowledge = 1u << 12;  // profile position mode
}  // namespace sw

// Controlword commands.
namespace cw {
inline constexpr uint16_t kDisableVoltage = 0x0000;
inline constexpr uint16_t kQuickStop = 0x0002;
inline constexpr uint16_t kShutdown = 0x0006;
inline constexpr uint16_t kSwitchOn = 0x0007;
inline constexpr uint16_t kEnableOperation = 0x000F;
inline constexpr uint16_t kFaultReset = 0x0080;  // rising edge
inline constexpr uint16_t kHalt = 0x0100;
inline constexpr uint16_t kNewSetpoint = 0x0010;  // profile position mode, bit 4 (rising edge)
inline constexpr uint16_t kChangeSetImmediately = 0x0020;  // profile position mode, bit 5
inline constexpr uint16_t kRelative = 0x0040;              // profile position mode, bit 6
}  // namespace cw

// Object dictionary indices.
namespace od {
inline constexpr uint16_t kDeviceType = 0x1000;
inline constexpr uint16_t kErrorRegister = 0x1001;
inline constexpr uint16_t kConsumerHeartbeat = 0x1016;
inline constexpr uint16_t kProducerHeartbeat = 0x1017;
inline constexpr uint16_t kRpdo1Comm = 0x1400;
inline constexpr uint16_t kRpdo1Map = 0x1600;
inline constexpr uint16_t kTpdo1Comm = 0x1800;
inline constexpr uint16_t kTpdo2Comm = 0x1801;
inline constexpr uint16_t kTpdo1Map = 0x1A00;
inline constexpr uint16_t kTpdo2Map = 0x1A01;
inline constexpr uint16_t kControlword = 0x6040;
inline constexpr uint16_t kStatusword = 0x6041;
inline constexpr uint16_t kQuickStopOptionCode = 0x605A;
inline constexpr uint16_t kModesOfOperation = 0x6060;
inline constexpr uint16_t kModesOfOperationDisplay = 0x6061;
inline constexpr uint16_t kPositionActual = 0x6064;
inline constexpr uint16_t kPositionWindow = 0x6067;
inline constexpr uint16_t kVelocityActual = 0x606C;
inline constexpr uint16_t kTargetPosition = 0x607A;
inline constexpr uint16_t kSoftwarePositionLimit = 0x607D;  // :01 min, :02 max
inline constexpr uint16_t kProfileVelocity = 0x6081;
inline constexpr uint16_t kProfileAcceleration = 0x6083;
inline constexpr uint16_t kProfileDeceleration = 0x6084;
inline constexpr uint16_t kQuickStopDeceleration = 0x6085;
inline constexpr uint16_t kTargetVelocity = 0x60FF;
}  // namespace od

inline constexpr uint32_t kPdoCobIdInvalid = 0x80000000u;  // bit 31 of a PDO's COB-ID entry
inline constexpr uint16_t kCia402Profile = 402;            // low 16 bits of 0x1000
inline constexpr int8_t kModeProfilePosition = 1;
inline constexpr int8_t kModeProfileVelocity = 3;

// A PDO mapping entry: index << 16 | sub-index << 8 | bit length.
constexpr uint32_t PdoMapEntry(uint16_t index, uint8_t sub, uint8_t bits) {
  return static_cast<uint32_t>(index) << 16 | static_cast<uint32_t>(sub) << 8 | bits;
}

namespace sdo_abort {
inline constexpr uint32_t kTimeout = 0x05040000;
inline constexpr uint32_t kBadCommand = 0x05040001;
inline constexpr uint32_t kWriteOnly = 0x06010001;
inline constexpr uint32_t kReadOnly = 0x06010002;
inline constexpr uint32_t kUnknownObject = 0x06020000;
inline constexpr uint32_t kCannotMap = 0x06040041;
inline constexpr uint32_t kMappingTooLong = 0x06040042;
inline constexpr uint32_t kLengthMismatch = 0x06070010;
inline constexpr uint32_t kNoSubIndex = 0x06090011;
inline constexpr uint32_t kValueRange = 0x06090030;
inline constexpr uint32_t kGeneral = 0x08000000;
inline constexpr uint32_t kDeviceState = 0x08000022;
}  // namespace sdo_abort

namespace emcy {
inline constexpr uint16_t kNoError = 0x0000;
inline constexpr uint16_t kGeneric = 0x1000;
inline constexpr uint16_t kOverCurrent = 0x2310;
inline constexpr uint16_t kHeartbeatLost = 0x8130;
inline constexpr uint16_t kPdoLength = 0x8210;
}  // namespace emcy

const char* ToString(PowerState s);
const char* ToString(NmtState s);

}  // namespace omninav::motor
