// SocketCAN against the real kernel (label hil_guest: run inside the HIL VM, where vcan exists).
// Each test makes its own vcan interface so tests running in parallel on vcan0 are not disturbed.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <thread>

#include "drivers/base/clock.h"
#include "drivers/can/socketcan_bus.h"

namespace omninav::can {
namespace {

int Sh(const std::string& cmd) {
  return std::system((cmd + " >/dev/null 2>&1").c_str());
}

class VcanInterface {
 public:
  explicit VcanInterface(std::string name) : name_(std::move(name)) {
    Sh("ip link del " + name_);
    ok_ = Sh("ip link add dev " + name_ + " type vcan") == 0 && up();
  }
  ~VcanInterface() { Sh("ip link del " + name_); }
  bool ok() const { return ok_; }
  bool up() { return Sh("ip link set " + name_ + " up") == 0; }
  bool down() { return Sh("ip link set " + name_ + " down") == 0; }
  bool recreate() {
    return Sh("ip link del " + name_) == 0 && Sh("ip link add dev " + name_ + " type vcan") == 0 &&
           up();
  }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  bool ok_ = false;
};

std::unique_ptr<SocketCanBus> OpenOrDie(const std::string& ifname,
                                        std::vector<can_filter> filters = {}) {
  SocketCanOptions o;
  o.interface = ifname;
  o.filters = std::move(filters);
  o.reopen_interval = Duration{0};
  auto bus = SocketCanBus::Open(o);
  EXPECT_TRUE(bus.ok()) << bus.status().ToString();
  return bus.ok() ? std::move(bus.value()) : nullptr;
}

// Waits (real time, bounded) for one frame: the kernel delivers asynchronously.
int ReceiveWithin(CanBus& bus, CanFrameEvent* ev, std::chrono::milliseconds limit) {
  const int w = bus.wait(limit);
  if (w <= 0) return w;
  return bus.receive(ev);
}

TEST(SocketCanHil, FramesCrossBetweenSocketsWithKernelTimestamps) {
  VcanInterface vcan("vcanomni0");
  ASSERT_TRUE(vcan.ok()) << "cannot create a vcan interface: is this the HIL VM?";
  auto a = OpenOrDie(vcan.name()), b = OpenOrDie(vcan.name());
  ASSERT_TRUE(a && b);
  MonotonicClock clock;
  const uint8_t d[] = {1, 2, 3, 4, 5, 6, 7, 8};
  const Timestamp before = clock.now();
  ASSERT_EQ(a->send(MakeFrame(0x181, d, 8)), 0);
  CanFrameEvent ev;
  ASSERT_EQ(ReceiveWithin(*b, &ev, std::chrono::milliseconds(1000)), 1);
  const Timestamp after = clock.now();
  EXPECT_EQ(ev.id(), 0x181u);
  EXPECT_EQ(ev.frame.len, 8);
  EXPECT_EQ(ev.frame.data[7], 8);
  // The kernel stamp, moved to CLOCK_MONOTONIC, lies between the send and our wake-up.
  EXPECT_GE(ev.timestamp, before - std::chrono::milliseconds(1));
  EXPECT_LE(ev.timestamp, after + std::chrono::milliseconds(1));
  EXPECT_EQ(a->receive(&ev), 0) << "own frames must not come back";
  EXPECT_EQ(a->stats().tx_frames, 1u);
  EXPECT_EQ(b->stats().rx_frames, 1u);
}

TEST(SocketCanHil, RawFilterKeepsOnlyTheIdsInUse) {
  VcanInterface vcan("vcanomni1");
  ASSERT_TRUE(vcan.ok());
  auto tx = OpenOrDie(vcan.name());
  auto rx = OpenOrDie(vcan.name(), {{0x280, 0x7F0}});
  ASSERT_TRUE(tx && rx);
  ASSERT_EQ(tx->send(MakeFrame(0x201, nullptr, 0)), 0);
  ASSERT_EQ(tx->send(MakeFrame(0x281, nullptr, 0)), 0);
  CanFrameEvent ev;
  ASSERT_EQ(ReceiveWithin(*rx, &ev, std::chrono::milliseconds(1000)), 1);
  EXPECT_EQ(ev.id(), 0x281u);
  EXPECT_EQ(rx->wait(std::chrono::milliseconds(50)), 0);
}

TEST(SocketCanHil, SurvivesTheInterfaceGoingDownUpAndBeingRecreated) {
  VcanInterface vcan("vcanomni2");
  ASSERT_TRUE(vcan.ok());
  auto tx = OpenOrDie(vcan.name());
  ASSERT_TRUE(tx);
  ASSERT_EQ(tx->send(MakeFrame(0x10, nullptr, 0)), 0);
  ASSERT_TRUE(vcan.down());
  EXPECT_EQ(tx->send(MakeFrame(0x10, nullptr, 0)), -ENETDOWN);
  ASSERT_TRUE(vcan.up());
  auto rx = OpenOrDie(vcan.name());
  ASSERT_TRUE(rx);
  int rc = tx->send(MakeFrame(0x11, nullptr, 0));
  if (rc < 0) rc = tx->send(MakeFrame(0x11, nullptr, 0));  // first call may only re-open
  ASSERT_EQ(rc, 0);
  CanFrameEvent ev;
  ASSERT_EQ(ReceiveWithin(*rx, &ev, std::chrono::milliseconds(1000)), 1);
  EXPECT_EQ(ev.id(), 0x11u);

  // Deleted and re-created: a new ifindex, the old binding is dead; the bus re-opens itself.
  const uint64_t gen = tx->fd_generation();
  ASSERT_TRUE(vcan.recreate());
  auto rx2 = OpenOrDie(vcan.name());
  ASSERT_TRUE(rx2);
  bool delivered = false;
  for (int attempt = 0; attempt < 5 && !delivered; ++attempt) {
    if (tx->send(MakeFrame(0x12, nullptr, 0)) != 0) continue;
    delivered = ReceiveWithin(*rx2, &ev, std::chrono::milliseconds(200)) == 1 && ev.id() == 0x12;
  }
  EXPECT_TRUE(delivered);
  EXPECT_GT(tx->fd_generation(), gen);
  EXPECT_GE(tx->stats().reopens, 1u);
}

}  // namespace
}  // namespace omninav::can
