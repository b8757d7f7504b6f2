#include "nav/vision/matcher.h"

#include <gtest/gtest.h>

#include "nav/vision/angles.h"
#include "nav/vision/feature_extractor.h"
#include "nav/vision/outlier_rejection.h"
#include "tests/nav/vision/synthetic_panorama.h"

namespace omninav {
namespace {

TEST(MatcherTest, ARotatedViewMatchesAndRejectionRecoversTheRotation) {
  auto fx = FeatureExtractor::Create();
  ASSERT_TRUE(fx.ok());
  const PanoramaGeometry g;
  const cv::Mat home = testing::TexturedPanorama(g.width_px, g.height_px, 11);
  // Robot turned 40 deg CCW: landmarks' bearings decrease by 40 deg; with columns running
  // clockwise (Vardy) their columns increase by 40 deg * 2 px/deg.
  const cv::Mat now = testing::RollColumns(home, 80);
  auto ref = fx->Extract(home, g);
  auto cur = fx->Extract(now, g);
  ASSERT_TRUE(ref.ok() && cur.ok());
  auto matches = MatchFeatures(*cur, *ref);
  ASSERT_TRUE(matches.ok());
  EXPECT_GT(matches->size(), ref->size() / 2);
  const RejectionResult r = RejectOutliers(*cur, *ref, *matches);
  EXPECT_TRUE(r.reason.empty());
  EXPECT_GT(r.inliers.size(), matches->size() * 9 / 10);
  EXPECT_NEAR(r.rotation_rad, RadFromDeg(40), RadFromDeg(0.5));
  EXPECT_GT(MatchingRatio(r.inliers.size(), ref->size()), 0.5);
  EXPECT_LE(MatchingRatio(r.inliers.size(), ref->size()), 1.0);
}

TEST(MatcherTest, DifferentPlacesGiveFewMatches) {
  auto fx = FeatureExtractor::Create();
  ASSERT_TRUE(fx.ok());
  const PanoramaGeometry g;
  auto a = fx->Extract(testing::TexturedPanorama(g.width_px, g.height_px, 21), g);
  auto b = fx->Extract(testing::TexturedPanorama(g.width_px, g.height_px, 22), g);
  ASSERT_TRUE(a.ok() && b.ok());
  auto m = MatchFeatures(*a, *b);
  ASSERT_TRUE(m.ok());
  EXPECT_LT(m->size(), a->size() / 5);
}

TEST(MatcherTest, EmptyAndMalformedSets) {
  FeatureSet empty;
  FeatureSet one;
  one.features.resize(1);
  one.descriptors = cv::Mat(1, 128, CV_32F, cv::Scalar(1));
  auto m = MatchFeatures(empty, one);
  ASSERT_TRUE(m.ok());
  EXPECT_TRUE(m->empty());
  FeatureSet bad = one;
  bad.descriptors = cv::Mat(2, 128, CV_32F);
  EXPECT_EQ(MatchFeatures(bad, one).status().code(), EINVAL);
  bad.descriptors = cv::Mat(1, 64, CV_32F);
  EXPECT_EQ(MatchFeatures(one, bad).status().code(), EINVAL);
  MatchOptions o;
  o.lowe_ratio = 0;
  EXPECT_FALSE(MatchFeatures(one, one, o).ok());
  EXPECT_EQ(MatchingRatio(3, 0), 0.0);
}

}  // namespace
}  // namespace omninav
