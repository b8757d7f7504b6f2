#include "drivers/base/clock.h"

#include <gtest/gtest.h>

#include <thread>

namespace omninav {
namespace {

using namespace std::chrono_literals;

TEST(SimClockTest, AdvancesOnlyForward) {
  SimClock c(Timestamp{100});
  c.advance_to(Timestamp{50});
  EXPECT_EQ(c.now(), Timestamp{100});
  c.advance(10ns);
  EXPECT_EQ(c.now(), Timestamp{110});
}

TEST(SimClockTest, SleeperWakesWhenTimeReachesDeadline) {
  SimClock c;
  std::atomic<bool> woke{false};
  std::thread t([&] {
    EXPECT_TRUE(c.sleep_until(Timestamp{1'000'000}));
    woke = true;
  });
  c.advance_to(Timestamp{999'999});
  c.advance_to(Timestamp{1'000'000});
  t.join();
  EXPECT_TRUE(woke.load());
  EXPECT_GE(c.now(), Timestamp{1'000'000});
}

TEST(SimClockTest, ShutdownReleasesSleepers) {
  SimClock c;
  std::thread t([&] { EXPECT_FALSE(c.sleep_until(Timestamp{1'000'000'000})); });
  c.shutdown();
  t.join();
  EXPECT_FALSE(c.sleep_until(Timestamp{0}));
}

TEST(MonotonicClockTest, SleepUntilAbsoluteDeadline) {
  MonotonicClock c;
  const Timestamp t0 = c.now();
  ASSERT_TRUE(c.sleep_until(t0 + 2ms));
  EXPECT_GE(c.now() - t0, 2ms);
}

}  // namespace
}  // namespace omninav
