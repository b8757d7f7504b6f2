#include "nav/vision/outlier_rejection.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

namespace omninav {
namespace {

// Hand-made sets: feature i of `cur` is matched to feature i of `ref`.
struct Pair {
  FeatureSet cur, ref;
  std::vector<FeatureMatch> matches;
  void Add(double b_cur, double s_cur, double b_ref, double s_ref) {
    Feature c, r;
    c.bearing_rad = static_cast<float>(WrapPi(b_cur));
    c.scale = static_cast<float>(s_cur);
    r.bearing_rad = static_cast<float>(WrapPi(b_ref));
    r.scale = static_cast<float>(s_ref);
    const int i = static_cast<int>(cur.features.size());
    cur.features.push_back(c);
    ref.features.push_back(r);
    matches.push_back({i, i, 1.0f});
  }
};

TEST(OutlierRejectionTest, KeepsTheRotationConsensusAndDropsScatteredMatches) {
  Pair p;
  cv::RNG rng(3);
  const double theta = 0.6;  // robot turned CCW
  for (int i = 0; i < 60; ++i) {
    const double b = rng.uniform(-kPi, kPi);
    p.Add(b - theta + rng.gaussian(0.1), 4.0, b, 4.0);  // true match with parallax noise
  }
  for (int i = 0; i < 30; ++i) p.Add(rng.uniform(-kPi, kPi), 4.0, rng.uniform(-kPi, kPi), 4.0);
  const RejectionResult r = RejectOutliers(p.cur, p.ref, p.matches);
  EXPECT_TRUE(r.reason.empty());
  EXPECT_NEAR(r.rotation_rad, theta, 0.05);
  int true_kept = 0;
  for (const FeatureMatch& m : r.inliers) true_kept += m.current < 60;
  EXPECT_GE(true_kept, 58);
  EXPECT_LE(static_cast<int>(r.inliers.size()) - true_kept, 12);  // ~1/4 of uniform outliers
}

TEST(OutlierRejectionTest, ImplausibleScaleChangesAreRejected) {
  Pair p;
  for (int i = 0; i < 10; ++i) p.Add(0.1 * i, 4.0, 0.1 * i, 4.0);
  p.Add(1.5, 40.0, 1.5, 4.0);  // 10x bigger: an octave confusion, not a landmark
  const RejectionResult r = RejectOutliers(p.cur, p.ref, p.matches);
  EXPECT_EQ(r.inliers.size(), 10u);
}

TEST(OutlierRejectionTest, NothingLeftGivesAReason) {
  Pair p;
  EXPECT_FALSE(RejectOutliers(p.cur, p.ref, p.matches).reason.empty());
  p.Add(0.0, 40.0, 0.0, 1.0);
  p.Add(1.0, 40.0, 1.0, 1.0);
  const RejectionResult r = RejectOutliers(p.cur, p.ref, p.matches);
  EXPECT_TRUE(r.inliers.empty());
  EXPECT_FALSE(r.reason.empty());
  // Out-of-range indices are ignored, not dereferenced.
  std::vector<FeatureMatch> bad = {{5, 0, 1.0f}, {-1, 0, 1.0f}};
  EXPECT_TRUE(RejectOutliers(p.cur, p.ref, bad).inliers.empty());
  EXPECT_TRUE(MakeCorrespondences(p.cur, p.ref, bad).empty());
}

}  // namespace
}  // namespace omninav
