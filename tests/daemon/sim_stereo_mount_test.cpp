// The simulations' true depth -> disparity drops in the left band what SGBM cannot match (a
// match left of the right image); it keeps what is nearer than SGBM's near limit (see the header).
#include "daemon/services/sim_stereo_mount.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>

namespace omninav::services {
namespace {

TEST(SimDisparityAsSgbm, KeepsInTheLeftBandOnlyWhatMatchesInsideTheRightImage) {
  const double fb = 160.0 * 0.12;  // 19.2 px m: 63 px is 0.305 m
  cv::Mat depth(4, 320, CV_32F, cv::Scalar(1.0));
  depth.at<float>(1, 200) = 0.31f;  // just beyond SGBM's near limit
  depth.at<float>(1, 201) = 0.20f;  // inside it: kept (not modelled)
  depth.at<float>(2, 200) = 0.0f;   // nothing seen
  depth.at<float>(3, 30) = 0.5f;    // 38.4 px at column 30: its match is left of the right image
  depth.at<float>(3, 40) = 0.5f;    // 38.4 px at column 40: inside
  obstacle::DisparityParams sgbm;
  sgbm.num_disparities_px = 64;
  ASSERT_TRUE(sgbm.recover_left_band);  // the default, as on the robot
  cv::Mat d;
  SimDisparityAsSgbm(depth, fb, sgbm, d);
  ASSERT_EQ(d.type(), CV_32F);
  ASSERT_EQ(d.size(), depth.size());
  EXPECT_FLOAT_EQ(d.at<float>(0, 19), 0.0f);   // 19.2 px > column 19
  EXPECT_FLOAT_EQ(d.at<float>(0, 20), 19.2f);  // the first column whose match is in the image
  EXPECT_FLOAT_EQ(d.at<float>(0, 319), 19.2f);
  EXPECT_EQ(d.at<float>(3, 30), 0.0f);
  EXPECT_NEAR(d.at<float>(3, 40), 38.4, 1e-3);
  EXPECT_NEAR(d.at<float>(1, 200), 19.2 / 0.31, 1e-3);
  EXPECT_NEAR(d.at<float>(1, 201), 19.2 / 0.20, 1e-3);
  EXPECT_EQ(d.at<float>(2, 200), 0.0f);
}

TEST(SimDisparityAsSgbm, WithoutTheRecoveryTheWholeBandIsEmpty) {
  cv::Mat depth(2, 320, CV_32F, cv::Scalar(1.0));
  obstacle::DisparityParams sgbm;
  sgbm.num_disparities_px = 64;
  sgbm.recover_left_band = false;
  cv::Mat d;
  SimDisparityAsSgbm(depth, 19.2, sgbm, d);
  EXPECT_EQ(d.at<float>(0, 63), 0.0f);
  EXPECT_EQ(d.at<float>(1, 20), 0.0f);
  EXPECT_FLOAT_EQ(d.at<float>(0, 64), 19.2f);  // the first column SGBM fills
}

TEST(SimDisparityAsSgbm, TheSimulatedPairSeesFortyFiveDegreesAndThirtyCentimetres) {
  const sim::StereoOptions so;
  const obstacle::StereoCalibration c = SimStereoCalibration(so);
  EXPECT_NEAR(std::atan2(0.5 * c.width_px, c.fx_px), M_PI / 4, 0.01);
  EXPECT_NEAR(c.fx_px * c.baseline_m / 63.0, 0.30, 0.01);
}

}  // namespace
}  // namespace omninav::services
