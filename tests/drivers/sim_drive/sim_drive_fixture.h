// The simulated drive (node 3) on an in-process bus with a "tool" endpoint that pokes it with raw
// frames the way can-utils would; shared by the drive's tests.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <optional>
#include <vector>

#include "drivers/base/clock.h"
#include "drivers/can/in_process_bus.h"
#include "drivers/motor/canopen_frames.h"
#include "drivers/sim/drive/sim_drive.h"

namespace omninav::sim::testing {

using namespace omninav::motor;  // NOLINT
using std::chrono::milliseconds;

inline can_frame MakeFrameBytes(uint32_t id, std::initializer_list<uint8_t> bytes) {
  std::vector<uint8_t> v(bytes);
  return can::MakeFrame(id, v.data(), static_cast<uint8_t>(v.size()));
}

class SimDriveTest : public ::testing::Test {
 protected:
  explicit SimDriveTest(const SimDriveOptions& options = Options())
      : clock_(Timestamp{std::chrono::seconds(1)}),
        net_(clock_),
        bus_(net_.connect("drive")),
        tool_(net_.connect("tool")),
        drive_(*bus_, options, clock_.now()) {}

  static SimDriveOptions Options() {
    SimDriveOptions o;
    o.node_id = 3;
    return o;
  }

  void run(Duration d) {
    const Timestamp end = clock_.now() + d;
    while (clock_.now() < end) {
      clock_.advance(milliseconds(1));
      drive_.step(clock_.now());
      drive_.process_bus();
    }
  }
  std::vector<can::CanFrameEvent> take() {
    std::vector<can::CanFrameEvent> out;
    can::CanFrameEvent ev;
    while (tool_->receive(&ev) == 1) out.push_back(ev);
    return out;
  }
  void tx(const can_frame& f) {
    ASSERT_EQ(tool_->send(f), 0);
    drive_.process_bus();
  }
  // One SDO exchange; the reply as decoded by a client.
  std::optional<SdoMessage> sdo(SdoMessage::Kind kind, uint16_t index, uint8_t sub,
                                uint32_t value = 0, uint8_t size = 4) {
    take();
    SdoMessage m;
    m.kind = kind;
    m.index = index;
    m.sub = sub;
    m.value = value;
    m.size = size;
    tx(EncodeSdo(3, m));
    for (const auto& ev : take())
      if (ev.id() == 0x583) return DecodeSdoResponse(ev.frame);
    return std::nullopt;
  }
  std::optional<SdoMessage> write(uint16_t i, uint8_t s, uint32_t v, uint8_t size) {
    return sdo(SdoMessage::Kind::kDownloadRequest, i, s, v, size);
  }
  std::optional<SdoMessage> read(uint16_t i, uint8_t s) {
    return sdo(SdoMessage::Kind::kUploadRequest, i, s);
  }
  void expect_ok_write(uint16_t i, uint8_t s, uint32_t v, uint8_t size) {
    auto r = write(i, s, v, size);
    ASSERT_TRUE(r) << std::hex << i;
    ASSERT_EQ(r->kind, SdoMessage::Kind::kDownloadResponse)
        << std::hex << i << ":" << int{s} << " abort 0x" << r->value;
  }

  SimClock clock_;
  can::InProcessCanNetwork net_;
  std::unique_ptr<can::CanBus> bus_, tool_;
  SimDrive drive_;
};

}  // namespace omninav::sim::testing
