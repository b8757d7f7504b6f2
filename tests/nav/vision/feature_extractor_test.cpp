#include "nav/vision/feature_extractor.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "nav/vision/angles.h"
#include "nav/vision/matcher.h"
#include "tests/nav/vision/synthetic_panorama.h"

namespace omninav {
namespace {

PanoramaGeometry DefaultGeometry() {
  PanoramaGeometry g;  // 720 x 180, Vardy convention, -0.40 .. 0.55 rad
  return g;
}

TEST(FeatureExtractorTest, FeaturesCarryBearingElevationAndStayInTheBand) {
  auto fx = FeatureExtractor::Create();
  ASSERT_TRUE(fx.ok());
  const PanoramaGeometry g = DefaultGeometry();
  const cv::Mat pano = testing::TexturedPanorama(g.width_px, g.height_px, 1);
  auto set = fx->Extract(pano, g);
  ASSERT_TRUE(set.ok()) << set.status().message();
  ASSERT_GT(set->size(), 50u);
  EXPECT_EQ(set->descriptors.rows, static_cast<int>(set->size()));
  EXPECT_EQ(set->descriptors.cols, 128);
  EXPECT_EQ(set->panorama_width_px, 720);
  for (const Feature& f : set->features) {
    EXPECT_NEAR(f.bearing_rad, g.BearingForColumn(f.x_px), 1e-5);
    EXPECT_NEAR(f.elevation_rad, g.ElevationForRow(f.y_px), 1e-5);
    EXPECT_GE(f.elevation_rad, fx->options().band_min_elevation_rad - 1e-6);
    EXPECT_LE(f.elevation_rad, fx->options().band_max_elevation_rad + 1e-6);
    EXPECT_GE(f.x_px, 0);
    EXPECT_LT(f.x_px, g.width_px);
    EXPECT_GT(f.scale, 0);
    EXPECT_GT(f.bearing_rad, -kPi - 1e-6);
    EXPECT_LE(f.bearing_rad, kPi + 1e-6);
  }
}

TEST(FeatureExtractorTest, ABlobOnTheSeamIsFoundAsOftenAsInTheMiddle) {
  // Across the seam (column 0 = the nose) a blob is neither lost nor found twice: it gives the
  // same keypoints as the same blob in the middle of the panorama.
  auto fx = FeatureExtractor::Create();
  ASSERT_TRUE(fx.ok());
  const PanoramaGeometry g = DefaultGeometry();
  const int row = static_cast<int>(g.RowForElevation(0.0));
  auto count_near = [&](int column) {
    cv::Mat pano(g.height_px, g.width_px, CV_8UC1, cv::Scalar(128));
    cv::circle(pano, {column, row}, 6, cv::Scalar(20), cv::FILLED, cv::LINE_AA);
    cv::circle(pano, {column + g.width_px, row}, 6, cv::Scalar(20), cv::FILLED, cv::LINE_AA);
    auto set = fx->Extract(pano, g);
    EXPECT_TRUE(set.ok());
    int n = 0;
    const double b0 = g.BearingForColumn(column);
    for (const Feature& f : set->features)
      if (std::abs(WrapPi(static_cast<double>(f.bearing_rad) - b0)) < RadFromDeg(8)) ++n;
    return n;
  };
  const int middle = count_near(360);
  EXPECT_GT(middle, 0);
  EXPECT_EQ(count_near(0), middle);
}

TEST(FeatureExtractorTest, ApproachingALandmarkGrowsItsScale) {
  // The same picture drawn 1.5x bigger, as it looks after the robot halved... moved closer.
  auto fx = FeatureExtractor::Create();
  ASSERT_TRUE(fx.ok());
  const PanoramaGeometry g = DefaultGeometry();
  const cv::Mat patch = testing::TexturedPanorama(60, 40, 5, 25);
  auto place = [&](double zoom) {
    cv::Mat pano(g.height_px, g.width_px, CV_8UC1, cv::Scalar(128));
    cv::Mat big;
    cv::resize(patch, big, cv::Size(), zoom, zoom, cv::INTER_CUBIC);
    big.copyTo(pano(cv::Rect(300, 90 - big.rows / 2, big.cols, big.rows)));
    return pano;
  };
  auto far = fx->Extract(place(1.0), g);
  auto near = fx->Extract(place(1.5), g);
  ASSERT_TRUE(far.ok() && near.ok());
  auto matches = MatchFeatures(*near, *far);
  ASSERT_TRUE(matches.ok());
  ASSERT_GT(matches->size(), 5u);
  std::vector<double> log_ratio;
  for (const FeatureMatch& m : *matches)
    log_ratio.push_back(std::log(near->features[static_cast<size_t>(m.current)].scale /
                                 far->features[static_cast<size_t>(m.reference)].scale));
  std::sort(log_ratio.begin(), log_ratio.end());
  EXPECT_NEAR(log_ratio[log_ratio.size() / 2], std::log(1.5), 0.15);
}

TEST(FeatureExtractorTest, HalfScaleDetectionMapsBackToPanoramaPixels) {
  FeatureOptions o;
  o.detection_scale = 0.5;
  auto fx = FeatureExtractor::Create(o);
  ASSERT_TRUE(fx.ok());
  const PanoramaGeometry g = DefaultGeometry();
  const cv::Mat pano = testing::TexturedPanorama(g.width_px, g.height_px, 2);
  auto set = fx->Extract(pano, g);
  ASSERT_TRUE(set.ok());
  ASSERT_GT(set->size(), 20u);
  for (const Feature& f : set->features) {
    EXPECT_LT(f.x_px, g.width_px);
    EXPECT_LT(f.y_px, g.height_px);
  }
}

TEST(FeatureExtractorTest, BadInputIsAnErrorAndBlankIsEmpty) {
  auto fx = FeatureExtractor::Create();
  ASSERT_TRUE(fx.ok());
  const PanoramaGeometry g = DefaultGeometry();
  EXPECT_FALSE(fx->Extract(cv::Mat(), g).ok());
  EXPECT_FALSE(fx->Extract(cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), g).ok());
  EXPECT_FALSE(fx->Extract(cv::Mat(g.height_px, g.width_px, CV_8UC3), g).ok());
  auto blank = fx->Extract(cv::Mat(g.height_px, g.width_px, CV_8UC1, cv::Scalar(90)), g);
  ASSERT_TRUE(blank.ok());
  EXPECT_TRUE(blank->empty());
  EXPECT_EQ(blank->descriptors.rows, 0);
  FeatureOptions bad;
  bad.detection_scale = 0;
  EXPECT_FALSE(FeatureExtractor::Create(bad).ok());
  bad = {};
  bad.band_min_elevation_rad = 1.0;
  EXPECT_FALSE(FeatureExtractor::Create(bad).ok());
}

}  // namespace
}  // namespace omninav
