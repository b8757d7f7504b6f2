#include "drivers/can/in_process_bus.h"

#include <gtest/gtest.h>

#include "drivers/base/clock.h"

namespace omninav::can {
namespace {

can_frame Frame(uint32_t id, std::initializer_list<uint8_t> bytes) {
  std::vector<uint8_t> v(bytes);
  return MakeFrame(id, v.data(), static_cast<uint8_t>(v.size()));
}

TEST(InProcessBus, EveryOtherEndpointSeesAFrameTheSenderDoesNot) {
  SimClock clock(Timestamp{std::chrono::milliseconds(5)});
  InProcessCanNetwork net(clock);
  auto a = net.connect("a"), b = net.connect("b"), c = net.connect("c");
  ASSERT_EQ(a->send(Frame(0x123, {1, 2, 3})), 0);
  CanFrameEvent ev;
  EXPECT_EQ(a->receive(&ev), 0);
  for (CanBus* peer : {b.get(), c.get()}) {
    ASSERT_EQ(peer->receive(&ev), 1);
    EXPECT_EQ(ev.id(), 0x123u);
    EXPECT_EQ(ev.frame.len, 3);
    EXPECT_EQ(ev.frame.data[2], 3);
    EXPECT_EQ(ev.timestamp, std::chrono::milliseconds(5));
    EXPECT_EQ(peer->receive(&ev), 0);
  }
  EXPECT_EQ(net.frames_on_bus(), 1u);
  EXPECT_EQ(b->stats().rx_frames, 1u);
  EXPECT_EQ(a->stats().tx_frames, 1u);
}

TEST(InProcessBus, KeepsSendOrder) {
  SimClock clock;
  InProcessCanNetwork net(clock);
  auto a = net.connect("a"), b = net.connect("b");
  for (uint32_t i = 0; i < 50; ++i) ASSERT_EQ(a->send(Frame(0x100 + i, {})), 0);
  CanFrameEvent ev;
  for (uint32_t i = 0; i < 50; ++i) {
    ASSERT_EQ(b->receive(&ev), 1);
    EXPECT_EQ(ev.id(), 0x100 + i);
  }
}

TEST(InProcessBus, FiltersLikeCanRaw) {
  SimClock clock;
  InProcessCanNetwork net(clock);
  auto tx = net.connect("tx");
  auto rx = net.connect("rx", {{0x180, 0x7F0}}, /*error_mask=*/CAN_ERR_BUSOFF);
  ASSERT_EQ(tx->send(Frame(0x181, {})), 0);
  ASSERT_EQ(tx->send(Frame(0x201, {})), 0);
  ASSERT_EQ(tx->send(Frame(0x18F, {})), 0);
  net.broadcast_error(MakeErrorFrame(CAN_ERR_RESTARTED));
  net.broadcast_error(MakeErrorFrame(CAN_ERR_BUSOFF));
  CanFrameEvent ev;
  ASSERT_EQ(rx->receive(&ev), 1);
  EXPECT_EQ(ev.id(), 0x181u);
  ASSERT_EQ(rx->receive(&ev), 1);
  EXPECT_EQ(ev.id(), 0x18Fu);
  ASSERT_EQ(rx->receive(&ev), 1);
  EXPECT_TRUE(ev.is_error());
  EXPECT_TRUE(DecodeError(ev.frame).bus_off);
  EXPECT_EQ(rx->receive(&ev), 0);
}

TEST(InProcessBus, FullReceiveQueueDropsAndCounts) {
  SimClock clock;
  InProcessBusOptions o;
  o.rx_queue_frames = 4;
  InProcessCanNetwork net(clock, o);
  auto tx = net.connect("tx"), rx = net.connect("rx");
  for (int i = 0; i < 10; ++i) ASSERT_EQ(tx->send(Frame(0x10, {})), 0);
  EXPECT_EQ(rx->stats().rx_overflows, 6u);
  CanFrameEvent ev;
  int got = 0;
  while (rx->receive(&ev) == 1) ++got;
  EXPECT_EQ(got, 4);
}

TEST(InProcessBus, FdIsReadableExactlyWhileFramesArePending) {
  SimClock clock;
  InProcessCanNetwork net(clock);
  auto tx = net.connect("tx"), rx = net.connect("rx");
  ASSERT_GE(rx->fd(), 0);
  EXPECT_EQ(rx->wait(Duration{0}), 0);
  ASSERT_EQ(tx->send(Frame(0x10, {})), 0);
  ASSERT_EQ(tx->send(Frame(0x11, {})), 0);
  EXPECT_EQ(rx->wait(Duration{0}), 1);
  CanFrameEvent ev;
  ASSERT_EQ(rx->receive(&ev), 1);
  EXPECT_EQ(rx->wait(Duration{0}), 1);
  ASSERT_EQ(rx->receive(&ev), 1);
  EXPECT_EQ(rx->wait(Duration{0}), 0);
}

TEST(InProcessBus, RejectsOversizedDlcAndEndpointsMayLeave) {
  SimClock clock;
  InProcessCanNetwork net(clock);
  auto tx = net.connect("tx");
  can_frame f{};
  f.len = 9;
  EXPECT_EQ(tx->send(f), -EINVAL);
  { auto gone = net.connect("gone"); }
  EXPECT_EQ(tx->send(Frame(0x1, {})), 0);
}

TEST(InProcessBus, TapSeesEveryFrameWithItsSender) {
  SimClock clock;
  InProcessCanNetwork net(clock);
  std::vector<std::string> senders;
  net.set_tap([&](const CanFrameEvent&, const std::string& s) { senders.push_back(s); });
  auto a = net.connect("a"), b = net.connect("b");
  ASSERT_EQ(a->send(Frame(0x1, {})), 0);
  ASSERT_EQ(b->send(Frame(0x2, {})), 0);
  EXPECT_EQ(senders, (std::vector<std::string>{"a", "b"}));
}

}  // namespace
}  // namespace omninav::can
