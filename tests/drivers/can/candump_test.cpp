#include "drivers/can/candump.h"

#include <gtest/gtest.h>

#include "drivers/can/socketcan_bus.h"

namespace omninav::can {
namespace {

TEST(Candump, FormatsLikeCandumpMinusL) {
  const uint8_t d[] = {0x0F, 0x00, 0x10, 0x27, 0x00, 0x00};
  CanFrameEvent ev{MakeFrame(0x201, d, 6), Timestamp{1'700'000'000'123'456'789}};
  EXPECT_EQ(FormatCandumpLine(ev, "vcan0"), "(1700000000.123456) vcan0 201#0F0010270000");
  CanFrameEvent sync{MakeFrame(0x80, nullptr, 0), Timestamp{2'000'000}};
  EXPECT_EQ(FormatCandumpLine(sync, "vcan0"), "(0.002000) vcan0 080#");
  CanFrameEvent err{MakeErrorFrame(CAN_ERR_BUSOFF), Timestamp{0}};
  EXPECT_EQ(FormatCandumpLine(err, "can0"), "(0.000000) can0 20000040#0000000000000000");
}

TEST(Candump, ParsesWhatItFormatsAndWhatCandumpWrites) {
  auto r = ParseCandumpLine("(1702400000.004211) vcan0 581#4B41600027020000");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->interface, "vcan0");
  EXPECT_EQ(r->event.id(), 0x581u);
  EXPECT_EQ(r->event.frame.len, 8);
  EXPECT_EQ(r->event.frame.data[0], 0x4B);
  EXPECT_EQ(r->event.timestamp.count(), 1'702'400'000'004'211'000);
  const uint8_t d[] = {0xAA, 0x55};
  CanFrameEvent ev{MakeFrame(0x7FF, d, 2), Timestamp{42'000'000'000}};
  auto back = ParseCandumpLine(FormatCandumpLine(ev, "x"));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->event.frame.can_id, ev.frame.can_id);
  EXPECT_EQ(back->event.frame.data[1], 0x55);
  EXPECT_EQ(back->event.timestamp, ev.timestamp);
  auto err = ParseCandumpLine("(0.000000) can0 20000040#0000000000000000");
  ASSERT_TRUE(err.ok());
  EXPECT_TRUE(err->event.is_error());
  EXPECT_TRUE(DecodeError(err->event.frame).bus_off);
  auto rtr = ParseCandumpLine("(1.5) can0 701#R");
  ASSERT_TRUE(rtr.ok());
  EXPECT_TRUE(rtr->event.is_rtr());
  EXPECT_EQ(rtr->event.timestamp, std::chrono::milliseconds(1500));
}

TEST(Candump, RejectsMalformedLines) {
  for (const char* bad : {"", "1.0 vcan0 123#00", "(1.0) vcan0", "(1.0) vcan0 12#00",
                          "(1.0) vcan0 123#0", "(1.0) vcan0 123#ZZ", "(x.0) vcan0 123#00",
                          "(1.0) vcan0 123#001122334455667788", "(1.0) vcan0 123##100"}) {
    EXPECT_FALSE(ParseCandumpLine(bad).ok()) << bad;
  }
}

TEST(SocketCan, OpeningAMissingInterfaceFailsWithAClearError) {
  // On a kernel without CAN this is EAFNOSUPPORT, on one with CAN it is ENODEV: either way a
  // Status with context, never a crash or a half-open bus.
  SocketCanOptions o;
  o.interface = "omninav-nope";
  auto bus = SocketCanBus::Open(o);
  ASSERT_FALSE(bus.ok());
  EXPECT_TRUE(bus.status().code() == EAFNOSUPPORT || bus.status().code() == ENODEV)
      << bus.status().ToString();
  EXPECT_FALSE(bus.status().message().empty());
  o.interface = "a-name-far-too-long-for-ifnamsiz";
  EXPECT_FALSE(SocketCanBus::Open(o).ok());
}

}  // namespace
}  // namespace omninav::can
