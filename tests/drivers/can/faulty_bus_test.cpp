#include "drivers/can/faulty_bus.h"

#include <gtest/gtest.h>

#include "drivers/can/in_process_bus.h"

namespace omninav::can {
namespace {

can_frame Frame(uint32_t id) {
  return MakeFrame(id, nullptr, 0);
}

std::vector<uint32_t> Drain(CanBus& bus) {
  std::vector<uint32_t> ids;
  CanFrameEvent ev;
  while (bus.receive(&ev) == 1) ids.push_back(ev.is_error() ? 0xFFFFFFFF : ev.id());
  return ids;
}

TEST(FaultyBus, DropsAboutTheConfiguredShareAndIsRepeatable) {
  auto run = [](uint64_t seed) {
    SimClock clock;
    InProcessCanNetwork net(clock);
    auto tx = net.connect("tx"), inner = net.connect("rx");
    CanFaultOptions o;
    o.rx_drop_probability = 0.25;
    o.seed = seed;
    FaultyCanBus rx(*inner, clock, o);
    std::vector<uint32_t> got;
    for (uint32_t i = 0; i < 2000; ++i) {
      EXPECT_EQ(tx->send(Frame(i & 0x7FF)), 0);
      for (uint32_t id : Drain(rx)) got.push_back(id);
    }
    EXPECT_EQ(got.size() + rx.fault_stats().rx_dropped, 2000u);
    return got;
  };
  auto a = run(7), b = run(7), c = run(8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_GT(a.size(), 1400u);
  EXPECT_LT(a.size(), 1600u);
}

TEST(FaultyBus, DuplicatesOnlyMatchingIds) {
  SimClock clock;
  InProcessCanNetwork net(clock);
  auto tx = net.connect("tx"), inner = net.connect("rx");
  CanFaultOptions o;
  o.rx_duplicate_probability = 1.0;
  o.match_id = 0x180;
  o.match_mask = 0x7FF;
  FaultyCanBus rx(*inner, clock, o);
  ASSERT_EQ(tx->send(Frame(0x180)), 0);
  ASSERT_EQ(tx->send(Frame(0x181)), 0);
  EXPECT_EQ(Drain(rx), (std::vector<uint32_t>{0x180, 0x180, 0x181}));
}

TEST(FaultyBus, DelayedFramesComeOutWhenTheirTimeHasCome) {
  SimClock clock;
  InProcessCanNetwork net(clock);
  auto tx = net.connect("tx"), inner = net.connect("rx");
  CanFaultOptions o;
  o.rx_delay_probability = 1.0;
  o.delay = std::chrono::milliseconds(20);
  o.match_id = 0x280;
  o.match_mask = 0x7FF;
  FaultyCanBus rx(*inner, clock, o);
  ASSERT_EQ(tx->send(Frame(0x280)), 0);
  ASSERT_EQ(tx->send(Frame(0x281)), 0);
  EXPECT_EQ(Drain(rx), (std::vector<uint32_t>{0x281}));
  clock.advance(std::chrono::milliseconds(19));
  EXPECT_TRUE(Drain(rx).empty());
  clock.advance(std::chrono::milliseconds(1));
  EXPECT_EQ(Drain(rx), (std::vector<uint32_t>{0x280}));
}

TEST(FaultyBus, TxDelayAndDropHappenOnTheWire) {
  SimClock clock;
  InProcessCanNetwork net(clock);
  auto inner = net.connect("tx"), rx = net.connect("rx");
  CanFaultOptions o;
  o.tx_delay_probability = 1.0;
  o.delay = std::chrono::milliseconds(5);
  FaultyCanBus tx(*inner, clock, o);
  ASSERT_EQ(tx.send(Frame(0x10)), 0);
  EXPECT_TRUE(Drain(*rx).empty());
  clock.advance(std::chrono::milliseconds(5));
  CanFrameEvent ev;
  EXPECT_EQ(tx.receive(&ev), 0);  // flushes the held send
  EXPECT_EQ(Drain(*rx), (std::vector<uint32_t>{0x10}));
  CanFaultOptions drop_all;
  drop_all.tx_drop_probability = 1.0;
  tx.set_options(drop_all);
  ASSERT_EQ(tx.send(Frame(0x11)), 0);
  EXPECT_TRUE(Drain(*rx).empty());
  EXPECT_EQ(tx.fault_stats().tx_dropped, 1u);
}

TEST(FaultyBus, InjectedEnobufsAndDownAndErrors) {
  SimClock clock;
  InProcessCanNetwork net(clock);
  auto inner = net.connect("tx"), rx = net.connect("rx");
  FaultyCanBus tx(*inner, clock);
  tx.inject_enobufs(2);
  EXPECT_EQ(tx.send(Frame(0x1)), -ENOBUFS);
  EXPECT_EQ(tx.send(Frame(0x1)), -ENOBUFS);
  EXPECT_EQ(tx.send(Frame(0x1)), 0);
  tx.set_down(true);
  EXPECT_EQ(tx.send(Frame(0x1)), -ENETDOWN);
  tx.set_down(false);
  EXPECT_EQ(tx.stats().tx_failed, 3u);
  tx.inject_error(MakeErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE));
  CanFrameEvent ev;
  ASSERT_EQ(tx.receive(&ev), 1);
  ASSERT_TRUE(ev.is_error());
  EXPECT_TRUE(DecodeError(ev.frame).error_passive);
  EXPECT_FALSE(DecodeError(ev.frame).bus_off);
  EXPECT_EQ(Drain(*rx), (std::vector<uint32_t>{0x1}));
}

}  // namespace
}  // namespace omninav::can
