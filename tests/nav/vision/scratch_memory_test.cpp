// The allocator policy of scratch_memory.h: memory a "frame" frees is reused by the next frame
// without page faults. The frame is shaped like SIFT's: many 2 MB blocks, 32 MB in all, which
// glibc's default policy trims off the heap (or unmaps) on free.
#include "nav/vision/scratch_memory.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstring>
#include <memory>
#include <vector>

namespace omninav {
namespace {

// Under AddressSanitizer the allocator is ASan's, not glibc's: its mallopt does nothing and
// returns 0, so the policy is (rightly) reported as not applied (etc/dev/sanitize.sh asan).
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
long MinorFaults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}

// Allocates, touches every page of and frees `blocks` x `bytes`; returns the minor page faults
// that took.
long Frame(int blocks, size_t bytes) {
  const long before = MinorFaults();
  {
    std::vector<std::unique_ptr<char[]>> held;
    for (int i = 0; i < blocks; ++i) {
      held.emplace_back(new char[bytes]);
      std::memset(held.back().get(), i, bytes);
    }
  }
  return MinorFaults() - before;
}

TEST(ScratchMemoryTest, AFrameReusesThePreviousFramesMemoryWithoutPageFaults) {
  ASSERT_TRUE(KeepFreedMemoryForReuse());
  EXPECT_TRUE(KeepFreedMemoryForReuse());  // idempotent
  constexpr int kBlocks = 16;
  constexpr size_t kBytes = size_t{2} << 20;
  const long pages = static_cast<long>(kBlocks * kBytes / 4096);
  Frame(kBlocks, kBytes);  // the first frame maps the memory
  const long second = Frame(kBlocks, kBytes);
  const long third = Frame(kBlocks, kBytes);
  // Without the policy each frame faults every page in again (~8192 here).
  EXPECT_LT(second, pages / 20) << "pages " << pages;
  EXPECT_LT(third, pages / 20) << "pages " << pages;
}
#else
TEST(ScratchMemoryTest, OtherAllocatorsAreLeftAlone) {
  EXPECT_FALSE(KeepFreedMemoryForReuse());
}
#endif

}  // namespace
}  // namespace omninav
