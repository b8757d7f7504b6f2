#include "drivers/base/triple_buffer.h"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

namespace omninav {
namespace {

TEST(TripleBufferTest, ConsumerGetsNewestAndDropsAreCounted) {
  TripleBuffer<int> tb;
  EXPECT_FALSE(tb.fetch());
  tb.back() = 1;
  tb.publish();
  tb.back() = 2;
  tb.publish();
  ASSERT_TRUE(tb.fetch());
  EXPECT_EQ(tb.front(), 2);
  EXPECT_EQ(tb.dropped(), 1u);
  EXPECT_FALSE(tb.fetch());
  EXPECT_EQ(tb.front(), 2);
}

TEST(TripleBufferTest, ThreadedHandoffIsMonotonicAndComplete) {
  TripleBuffer<std::vector<int>> tb;
  constexpr int kN = 50000;
  std::thread producer([&] {
    for (int i = 1; i <= kN; ++i) {
      auto& v = tb.back();
      v.assign(16, i);
      tb.publish();
    }
  });
  int last = 0;
  bool bad = false;
  while (last < kN) {
    if (tb.fetch()) {
      const auto& v = tb.front();
      for (int x : v) bad |= (x != v[0]);
      bad |= v[0] < last;
      last = v[0];
    }
  }
  producer.join();
  EXPECT_FALSE(bad);
  EXPECT_EQ(tb.published(), static_cast<uint64_t>(kN));
}

}  // namespace
}  // namespace omninav
