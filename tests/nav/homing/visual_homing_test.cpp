// VisualHoming end to end on synthetic panoramas, and its defined results for bad input: an empty
// or mis-sized image is an error; no features, no matches, malformed sets or everything rejected
// give has_vector = false with a reason; no output is ever NaN.
#include "nav/homing/visual_homing.h"

#include <gtest/gtest.h>

#include <cmath>

#include "nav/vision/angles.h"
#include "tests/nav/vision/synthetic_panorama.h"

namespace omninav {
namespace {

void ExpectFinite(const HomingObservation& o) {
  EXPECT_TRUE(std::isfinite(o.home.vx) && std::isfinite(o.home.vy));
  EXPECT_TRUE(std::isfinite(o.home.confidence));
  EXPECT_TRUE(std::isfinite(o.rotation_rad));
  EXPECT_TRUE(std::isfinite(o.matching_ratio));
  EXPECT_TRUE(std::isfinite(o.score.entropy));
  if (o.home.rotation_rad) {
    EXPECT_TRUE(std::isfinite(*o.home.rotation_rad));
  }
}

class VisualHomingTest : public ::testing::TestWithParam<HomingMethod> {
 protected:
  static Result<FeatureSet> Textured(VisualHoming& vh, uint64_t seed) {
    return vh.Extract(
        testing::TexturedPanorama(vh.geometry().width_px, vh.geometry().height_px, seed));
  }
  VisualHoming Make() {
    VisualHomingOptions o;
    o.method = GetParam();
    auto vh = VisualHoming::Create(OmniCalibration{}, o);
    EXPECT_TRUE(vh.ok()) << vh.status().message();
    return std::move(*vh);
  }
};

TEST_P(VisualHomingTest, TheGoalViewItselfGivesNoMotionAndARotatedOneItsRotation) {
  VisualHoming vh = Make();
  const PanoramaGeometry& g = vh.geometry();
  const cv::Mat home = testing::TexturedPanorama(g.width_px, g.height_px, 5);
  auto goal = vh.Extract(home);
  ASSERT_TRUE(goal.ok());
  const HomingObservation same = vh.Compare(*goal, *goal);
  ASSERT_TRUE(same.has_vector) << same.reason;
  EXPECT_TRUE(same.reason.empty());
  EXPECT_NEAR(same.home.norm(), 0.0, 1e-9);
  // All but the few keypoints SIFT duplicates with a second orientation (twins fail the ratio
  // test against each other).
  EXPECT_GE(same.positive_matches, goal->size() * 95 / 100);
  EXPECT_GT(same.matching_ratio, 0.95);
  ASSERT_TRUE(same.home.rotation_rad);
  EXPECT_NEAR(*same.home.rotation_rad, 0.0, 1e-9);
  ExpectFinite(same);
  // Turned 30 deg CCW in place: columns shift by 60 px to the right (Vardy: clockwise columns).
  auto turned = vh.Extract(testing::RollColumns(home, 60));
  ASSERT_TRUE(turned.ok());
  const HomingObservation rot = vh.Compare(*turned, *goal);
  ASSERT_TRUE(rot.has_vector) << rot.reason;
  EXPECT_NEAR(rot.rotation_rad, RadFromDeg(30), RadFromDeg(0.5));
  ASSERT_TRUE(rot.home.rotation_rad);
  EXPECT_NEAR(*rot.home.rotation_rad, RadFromDeg(30), RadFromDeg(1.0));
  EXPECT_GT(rot.score.entropy, 0.0);
  ExpectFinite(rot);
}

TEST_P(VisualHomingTest, NoFeaturesOrNoMatchesIsAReasonNotACrash) {
  VisualHoming vh = Make();
  const PanoramaGeometry& g = vh.geometry();
  auto goal = Textured(vh, 7);
  ASSERT_TRUE(goal.ok());
  auto blank = vh.Extract(cv::Mat(g.height_px, g.width_px, CV_8UC1, cv::Scalar(90)));
  ASSERT_TRUE(blank.ok());
  EXPECT_TRUE(blank->empty());

  const HomingObservation a = vh.Compare(*blank, *goal);
  EXPECT_FALSE(a.has_vector);
  EXPECT_EQ(a.reason, "no features in the current view");
  EXPECT_EQ(a.positive_matches, 0u);
  EXPECT_FALSE(a.score.acceptable);
  ExpectFinite(a);
  const HomingObservation b = vh.Compare(*goal, *blank);
  EXPECT_FALSE(b.has_vector);
  EXPECT_EQ(b.reason, "goal has no features");
  ExpectFinite(b);

  // A different place: whatever little matches is rejected or gives a finite vector.
  auto other = Textured(vh, 8);
  ASSERT_TRUE(other.ok());
  const HomingObservation c = vh.Compare(*other, *goal);
  if (!c.has_vector) {
    EXPECT_FALSE(c.reason.empty());
  }
  ExpectFinite(c);
}

TEST_P(VisualHomingTest, AllMatchesRejectedIsAReason) {
  VisualHoming vh = Make();
  auto goal = Textured(vh, 9);
  ASSERT_TRUE(goal.ok());
  ASSERT_GT(goal->size(), 10u);
  // Every current feature's size is 8x its goal twin's: an implausible scale change for every
  // match, so the geometric rejection keeps none.
  FeatureSet blown = *goal;
  for (Feature& f : blown.features) f.scale *= 8.0f;
  const HomingObservation o = vh.Compare(blown, *goal);
  EXPECT_FALSE(o.has_vector);
  EXPECT_GT(o.matches, 0u);
  EXPECT_EQ(o.positive_matches, 0u);
  EXPECT_NE(o.reason.find("scale"), std::string::npos) << o.reason;
  ExpectFinite(o);
}

TEST_P(VisualHomingTest, MalformedSetsAndBadImagesAreErrors) {
  VisualHoming vh = Make();
  const PanoramaGeometry& g = vh.geometry();
  auto goal = Textured(vh, 3);
  ASSERT_TRUE(goal.ok());
  FeatureSet bad = *goal;
  bad.descriptors = bad.descriptors.rowRange(0, bad.descriptors.rows / 2).clone();
  const HomingObservation o = vh.Compare(bad, *goal);
  EXPECT_FALSE(o.has_vector);
  EXPECT_NE(o.reason.find("descriptor rows"), std::string::npos) << o.reason;
  ExpectFinite(o);
  // Non-finite geometry in a feature is skipped, never propagated.
  FeatureSet nan = *goal;
  nan.features[0].bearing_rad = std::nanf("");
  nan.features[1].scale = std::nanf("");
  const HomingObservation p = vh.Compare(nan, *goal);
  EXPECT_TRUE(p.has_vector) << p.reason;
  ExpectFinite(p);

  EXPECT_EQ(vh.Features(cv::Mat()).status().code(), EINVAL);
  EXPECT_EQ(vh.Features(cv::Mat(10, 10, CV_8UC3, cv::Scalar::all(0))).status().code(), EINVAL);
  EXPECT_EQ(vh.Extract(cv::Mat()).status().code(), EINVAL);
  EXPECT_EQ(vh.Extract(cv::Mat(g.height_px, g.width_px + 1, CV_8UC1)).status().code(), EINVAL);
  EXPECT_EQ(vh.Extract(cv::Mat(g.height_px, g.width_px, CV_32F)).status().code(), EINVAL);
}

INSTANTIATE_TEST_SUITE_P(Methods, VisualHomingTest,
                         ::testing::Values(HomingMethod::kScale, HomingMethod::kIbvs),
                         [](const ::testing::TestParamInfo<HomingMethod>& p) {
                           return p.param == HomingMethod::kScale ? std::string("Scale")
                                                                  : std::string("Ibvs");
                         });

}  // namespace
}  // namespace omninav
