// SGBM as configured for the robot, on a real stereo pair with ground truth: the Middlebury 2006
// "Aloe" pair that Debian's opencv-doc ships (examples/data/aloeL.jpg, aloeR.jpg, aloeGT.png).
//
// Convention (checked here, not assumed): aloeGT.png is 8-bit, the same size as the images
// (1282 x 1110), value = left-image disparity in pixels, 0 = unknown. The median ratio of SGBM's
// disparity to the GT value comes out at 1.00, which the test asserts.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "nav/obstacle/stereo_obstacles.h"

namespace omninav::obstacle {
namespace {

const std::string kDir = "/usr/share/doc/opencv-doc/examples/data/";

bool Exists(const std::string& p) {
  return std::ifstream(p).good();
}

TEST(AloeTest, SgbmAgreesWithGroundTruth) {
  if (!Exists(kDir + "aloeL.jpg")) {
    // opencv-doc is in etc/dev/debian-packages.txt; CI must have it.
    if (std::getenv("CI") != nullptr) FAIL() << "opencv-doc missing: " << kDir;
    GTEST_SKIP() << "opencv-doc not installed (apt-get install opencv-doc)";
  }
  const cv::Mat left = cv::imread(kDir + "aloeL.jpg", cv::IMREAD_COLOR);
  const cv::Mat right = cv::imread(kDir + "aloeR.jpg", cv::IMREAD_COLOR);
  const cv::Mat gt = cv::imread(kDir + "aloeGT.png", cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(left.empty());
  ASSERT_FALSE(right.empty());
  ASSERT_EQ(gt.type(), CV_8UC1);
  ASSERT_EQ(gt.size(), left.size());
  double gt_max = 0;
  cv::minMaxLoc(gt, nullptr, &gt_max);

  DisparityParams p;
  p.num_disparities_px = 16 * (static_cast<int>(gt_max) / 16 + 1);  // covers the scene: 224
  p.block_size_px = 5;
  DisparityComputer sgbm(p);
  cv::Mat disp;
  ASSERT_TRUE(sgbm.Compute(left, right, disp).ok());
  ASSERT_EQ(disp.size(), gt.size());

  std::vector<float> ratio;
  long known = 0, known_matchable = 0, covered = 0, within1 = 0, within2 = 0, within1_m = 0,
       within2_m = 0, covered_within2 = 0;
  // The left band (x < num disparities), which SGBM alone leaves empty (recover_left_band).
  long band_matchable = 0, band_within2 = 0, band_covered = 0, band_covered_within2 = 0,
       beyond_column = 0;
  for (int y = 0; y < gt.rows; ++y) {
    for (int x = 0; x < gt.cols; ++x) {
      const int g = gt.at<uint8_t>(y, x);
      if (g == 0) continue;
      ++known;
      // A pixel whose match would lie left of the right image (g > x) cannot be matched at all.
      const bool matchable = x >= g;
      const bool band = x < p.num_disparities_px;
      known_matchable += matchable;
      band_matchable += band && matchable;
      const float d = disp.at<float>(y, x);
      if (!(d > 0)) continue;
      beyond_column += d > static_cast<float>(x);
      if (band) {
        ++band_covered;
        band_covered_within2 += std::fabs(d - static_cast<float>(g)) <= 2.0f;
        band_within2 += matchable && std::fabs(d - static_cast<float>(g)) <= 2.0f;
      }
      ++covered;
      ratio.push_back(d / static_cast<float>(g));
      const float e = std::fabs(d - static_cast<float>(g));
      within1 += e <= 1.0f;
      within2 += e <= 2.0f;
      covered_within2 += e <= 2.0f;
      if (matchable) {
        within1_m += e <= 1.0f;
        within2_m += e <= 2.0f;
      }
    }
  }
  ASSERT_GT(known, 100000);
  std::nth_element(ratio.begin(), ratio.begin() + static_cast<long>(ratio.size() / 2), ratio.end());
  const double median_ratio = ratio[ratio.size() / 2];
  const double f1 = static_cast<double>(within1) / known;
  const double f2 = static_cast<double>(within2) / known;
  const double f1m = static_cast<double>(within1_m) / known_matchable;
  const double f2m = static_cast<double>(within2_m) / known_matchable;
  const double cov = static_cast<double>(covered) / known;
  const double precision2 = static_cast<double>(covered_within2) / covered;
  std::printf(
      "aloe %dx%d, GT max %.0f px, SGBM %d disparities block %d:\n"
      "  median SGBM/GT %.3f; SGBM gives a disparity at %.1f %% of GT pixels\n"
      "  within 1 px: %.1f %% of all GT pixels, %.1f %% of matchable ones (GT <= x; band %d)\n"
      "  within 2 px: %.1f %% of all GT pixels, %.1f %% of matchable ones\n"
      "  of the disparities SGBM gives, %.1f %% are within 2 px\n"
      "  left band (x < %d): %ld matchable GT pixels, %.1f %% of them within 2 px; of the\n"
      "  disparities given there %.1f %% are within 2 px\n",
      gt.cols, gt.rows, gt_max, p.num_disparities_px, p.block_size_px, median_ratio, 100 * cov,
      100 * f1, 100 * f1m, p.num_disparities_px, 100 * f2, 100 * f2m, 100 * precision2,
      p.num_disparities_px, band_matchable, 100.0 * band_within2 / std::max(1L, band_matchable),
      100.0 * band_covered_within2 / std::max(1L, band_covered));
  EXPECT_NEAR(median_ratio, 1.0, 0.02);  // GT is in pixels at this resolution
  EXPECT_GT(f1m, 0.78);
  EXPECT_GT(f2m, 0.82);
  EXPECT_GT(precision2, 0.95);  // few wrong depths: what it reports can be trusted
  // The recovered band: filled, and as trustworthy as the rest; never a match into the padding.
  ASSERT_GT(band_matchable, 10000);
  EXPECT_GT(static_cast<double>(band_within2) / band_matchable, 0.6);
  EXPECT_GT(static_cast<double>(band_covered_within2) / band_covered, 0.95);
  EXPECT_EQ(beyond_column, 0);
}

}  // namespace
}  // namespace omninav::obstacle
