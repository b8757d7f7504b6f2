#include "drivers/can/can_bus.h"

#include <cstring>

namespace omninav::can {

CanErrorInfo DecodeError(const can_frame& f) {
  CanErrorInfo e;
  if (!(f.can_id & CAN_ERR_FLAG)) return e;
  const uint32_t cls = f.can_id & CAN_ERR_MASK;
  e.bus_off = cls & CAN_ERR_BUSOFF;
  e.restarted = cls & CAN_ERR_RESTARTED;
  e.tx_timeout = cls & CAN_ERR_TX_TIMEOUT;
  e.lost_arbitration = cls & CAN_ERR_LOSTARB;
  e.protocol_violation = cls & CAN_ERR_PROT;
  e.no_ack = cls & CAN_ERR_ACK;
  if ((cls & CAN_ERR_CRTL) && f.len >= 2) {
    const uint8_t c = f.data[1];
    e.error_passive = c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE);
    e.error_warning = c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING);
    e.rx_overflow = c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW);
  }
  return e;
}

can_frame MakeErrorFrame(uint32_t error_class, uint8_t controller_status) {
  can_frame f{};
  f.can_id = CAN_ERR_FLAG | (error_class & CAN_ERR_MASK);
  if (controller_status) f.can_id |= CAN_ERR_CRTL;
  f.len = CAN_ERR_DLC;
  f.data[1] = controller_status;
  return f;
}

can_frame MakeFrame(uint32_t id, const uint8_t* data, uint8_t dlc) {
  can_frame f{};
  f.can_id = id & CAN_SFF_MASK;
  f.len = dlc > CAN_MAX_DLEN ? CAN_MAX_DLEN : dlc;
  if (data && f.len) std::memcpy(f.data, data, f.len);
  return f;
}

}  // namespace omninav::can
