// The step path must not allocate (it runs on the control thread's cycle). This binary replaces
// the global operator new/delete with counting versions and drives the machine through every
// mode and phase, counting allocations made inside sm::Step only.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "tests/nav/statemachine/harness.h"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void* Allocate(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) {
  return Allocate(n);
}
void* operator new[](std::size_t n) {
  return Allocate(n);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}

namespace omninav::sm {
namespace {

void Count(bool entering) {
  g_counting.store(entering, std::memory_order_relaxed);
}

TEST(NoAllocTest, CounterWorks) {
  g_allocations = 0;
  Count(true);
  auto* p = new int(3);
  Count(false);
  delete p;
  EXPECT_EQ(g_allocations.load(), 1);
}

TEST(NoAllocTest, StepNeverAllocates) {
  g_allocations = 0;
  {
    testing::Harness h;
    h.around_step = Count;
    h.ToMapping();
    h.Send(CommandKind::kAddNode);  // rejected: store pending
    h.Send(CommandKind::kStopMapping);
    h.ToObstacleAvoidance();
    h.Steps(50);
    h.Send(CommandKind::kStop);
    h.ToFault();
  }
  {
    testing::Harness h;
    h.around_step = Count;
    h.ToPoseStabilization();
    h.SeeNode(2, 80, 0.0);
    h.Steps(h.p.homing_done_hold_cycles + 2);
    h.in.visual.rotation_valid = true;
    h.in.visual.rotation_rad = 0.2f;
    h.Steps(30);
    h.in.visual.rotation_rad = 0.0f;
    h.Steps(10);
    EXPECT_EQ(h.s.reason, Reason::kGoalReached);
  }
  {
    testing::Harness h;
    h.around_step = Count;
    h.ToPoseStabilization();
    h.SeeNode(2, 0, 0.5);
    h.Steps(static_cast<int>(h.p.homing_fail_timeout_s / testing::Harness::kDt) + 5);
    EXPECT_EQ(h.s.mode, Mode::kLocalizing);
  }
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
}  // namespace omninav::sm
