#include "drivers/base/latest.h"

#include <gtest/gtest.h>

#include <thread>

namespace omninav {
namespace {

struct Pose {
  double x, y, th;
  uint64_t n;
};

// Default member initialisers make a type non-trivial to construct but not to copy; such values
// must go through the mailbox (and compile warning-free).
struct Defaulted {
  double v_mps = 0.5;
  int code = 7;
};

TEST(LatestTest, EmptyUntilFirstWrite) {
  Latest<Pose> box;
  EXPECT_FALSE(box.read().has_value());
  EXPECT_EQ(box.version(), 0u);
  box.write({1, 2, 3, 4});
  auto v = box.read();
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->x, 1);
  EXPECT_EQ(v->n, 4u);
  EXPECT_EQ(box.version(), 1u);
}

TEST(LatestTest, TypesWithDefaultMemberInitialisers) {
  Latest<Defaulted> box;
  box.write({1.5, 3});
  auto v = box.read();
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->v_mps, 1.5);
  EXPECT_EQ(v->code, 3);
}

// Readers must never observe a torn value: every field of a written Pose carries the same n.
TEST(LatestTest, ConcurrentReadersNeverSeeTornValues) {
  Latest<Pose> box;
  constexpr uint64_t kWrites = 200000;
  std::atomic<bool> done{false};
  std::atomic<uint64_t> torn{0};
  std::thread reader([&] {
    uint64_t last = 0;
    while (!done.load()) {
      if (auto v = box.read()) {
        const double n = static_cast<double>(v->n);
        if (v->x != n || v->y != -n || v->th != 2 * n) torn.fetch_add(1);
        if (v->n < last) torn.fetch_add(1);  // never goes back in time
        last = v->n;
      }
    }
  });
  for (uint64_t i = 1; i <= kWrites; ++i) {
    const double n = static_cast<double>(i);
    box.write({n, -n, 2 * n, i});
  }
  done = true;
  reader.join();
  EXPECT_EQ(torn.load(), 0u);
  EXPECT_EQ(box.read()->n, kWrites);
}

}  // namespace
}  // namespace omninav
