#include "drivers/camera/stereo_pair.h"

#include <deque>

#include <gtest/gtest.h>

namespace omninav {
namespace {

using namespace std::chrono_literals;

// Stands in for a camera: delivers scripted frames in order, then ETIMEDOUT (no frame arrived),
// like a device whose ring is empty; an injected error is returned once at its position.
class ScriptedSource final : public FrameSource {
 public:
  void Add(Timestamp stamp, uint64_t seq) { script_.push_back({stamp, seq, 0}); }
  void AddError(int code) { script_.push_back({Timestamp{0}, 0, code}); }
  Status start() override {
    started_ = true;
    return fail_start_ ? Status(ENODEV, "scripted: no device") : Status::Ok();
  }
  void stop() override { started_ = false; }
  Status next(Frame& out, Duration) override {
    if (script_.empty()) return Status(ETIMEDOUT, "scripted: no frame");
    const Item it = script_.front();
    script_.pop_front();
    if (it.error) return Status(it.error, "scripted error");
    out.stamp = it.stamp;
    out.sequence = it.seq;
    out.image = cv::Mat(2, 2, CV_8UC1, cv::Scalar(static_cast<double>(it.seq)));
    return Status::Ok();
  }
  bool started_ = false;
  bool fail_start_ = false;

 private:
  struct Item {
    Timestamp stamp;
    uint64_t seq;
    int error;
  };
  std::deque<Item> script_;
};

Timestamp Ms(int64_t ms) {
  return std::chrono::milliseconds(ms);
}

TEST(DecidePair, WithinSkewPairsElseDropsTheOlder) {
  EXPECT_EQ(DecidePair(Ms(100), Ms(103), 5ms), PairDecision::kPair);
  EXPECT_EQ(DecidePair(Ms(103), Ms(100), 5ms), PairDecision::kPair);
  EXPECT_EQ(DecidePair(Ms(100), Ms(105), 5ms), PairDecision::kPair);  // bound inclusive
  EXPECT_EQ(DecidePair(Ms(100), Ms(106), 5ms), PairDecision::kDropLeft);
  EXPECT_EQ(DecidePair(Ms(120), Ms(100), 5ms), PairDecision::kDropRight);
}

TEST(StereoPairSource, PairsMatchingFramesAndDropsUnmatchedOnes) {
  ScriptedSource l, r;
  // 30 Hz pair, right lagging ~2 ms; the right camera misses its frame at 66 ms, and the left
  // one misses the frame at 133 ms.
  l.Add(Ms(0), 0);
  r.Add(Ms(2), 0);
  l.Add(Ms(33), 1);
  r.Add(Ms(35), 1);
  l.Add(Ms(66), 2);
  r.Add(Ms(101), 3);  // right 68 lost
  l.Add(Ms(100), 3);
  l.Add(Ms(166), 5);  // left 133 lost
  r.Add(Ms(135), 4);
  r.Add(Ms(168), 5);
  StereoPairSource s(l, r, {5ms});
  ASSERT_TRUE(s.start().ok());
  std::vector<std::pair<uint64_t, uint64_t>> got;
  StereoFrame p;
  for (;;) {
    const Status st = s.next(p, 10ms);
    if (!st.ok()) {
      EXPECT_EQ(st.code(), ETIMEDOUT);
      break;
    }
    EXPECT_LE(std::abs(p.skew.count()), Duration(5ms).count());
    EXPECT_EQ(p.skew, p.right.stamp - p.left.stamp);
    got.emplace_back(p.left.sequence, p.right.sequence);
  }
  const std::vector<std::pair<uint64_t, uint64_t>> want = {{0, 0}, {1, 1}, {3, 3}, {5, 5}};
  EXPECT_EQ(got, want);
  EXPECT_EQ(s.stats().pairs, 4u);
  EXPECT_EQ(s.stats().dropped_left, 1u);   // left 66 ms
  EXPECT_EQ(s.stats().dropped_right, 1u);  // right 135 ms
}

TEST(StereoPairSource, ErrorsPassThroughAndTheOtherSideIsKept) {
  ScriptedSource l, r;
  l.Add(Ms(0), 0);
  r.AddError(ENODEV);
  r.Add(Ms(1), 0);
  StereoPairSource s(l, r, {5ms});
  ASSERT_TRUE(s.start().ok());
  StereoFrame p;
  EXPECT_EQ(s.next(p, 10ms).code(), ENODEV);
  // The left frame taken before the error is still pending and pairs with the next right one.
  ASSERT_TRUE(s.next(p, 10ms).ok());
  EXPECT_EQ(p.left.sequence, 0u);
  EXPECT_EQ(p.right.stamp, Ms(1));
}

TEST(StereoPairSource, StartFailureStopsTheOtherCamera) {
  ScriptedSource l, r;
  r.fail_start_ = true;
  StereoPairSource s(l, r);
  EXPECT_EQ(s.start().code(), ENODEV);
  EXPECT_FALSE(l.started_);
  StereoPairOptions bad;
  bad.max_skew = -1ms;
  EXPECT_EQ(StereoPairSource(l, r, bad).start().code(), EINVAL);
}

}  // namespace
}  // namespace omninav
