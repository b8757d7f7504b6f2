#include "nav/vision/panorama.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "nav/vision/angles.h"

namespace omninav {
namespace {

TEST(PanoramaGeometryTest, VardyConventionColumnZeroIsNoseAndColumnsRunClockwise) {
  const PanoramaGeometry g = PanoramaGeometry::Vardy(720, 180, -0.4, 0.55);
  EXPECT_NEAR(g.BearingForColumn(0), 0.0, 1e-12);
  // A quarter of the way along is the robot's right: bearing -pi/2 (Vardy: 2 pi (1 - x/W)).
  EXPECT_NEAR(g.BearingForColumn(180), -kPi / 2, 1e-12);
  EXPECT_NEAR(g.BearingForColumn(540), kPi / 2, 1e-12);
  EXPECT_NEAR(std::abs(g.BearingForColumn(360)), kPi, 1e-12);
}

TEST(PanoramaGeometryTest, ColumnBearingRoundTripForEveryConvention) {
  for (int dir : {-1, 1}) {
    for (double offset : {0.0, 1.0, -2.5}) {
      PanoramaGeometry g;
      g.bearing_direction = dir;
      g.bearing_offset_rad = offset;
      for (double x = 0; x < g.width_px; x += 17.3) {
        const double b = g.BearingForColumn(x);
        EXPECT_NEAR(g.ColumnForBearing(b), x, 1e-9) << dir << " " << offset;
      }
    }
  }
  PanoramaGeometry g;
  for (double y = 0; y < g.height_px; y += 7.1)
    EXPECT_NEAR(g.RowForElevation(g.ElevationForRow(y)), y, 1e-9);
  EXPECT_GT(g.ElevationForRow(0), g.ElevationForRow(g.height_px - 1));  // top looks up
}

TEST(PanoramaGeometryTest, RejectsBadOptions) {
  PanoramaGeometry g;
  g.bearing_direction = 0;
  EXPECT_FALSE(g.Validate().ok());
  g = {};
  g.min_elevation_rad = g.max_elevation_rad;
  EXPECT_FALSE(g.Validate().ok());
  PanoramaOptions o;
  o.width_px = 0;
  EXPECT_FALSE(Unwrapper::Create(OmniCalibration{}, o).ok());
}

// Draws a bright dot where the calibration projects a ray, unwraps, and finds the dot again at
// the panorama pixel of the same bearing and elevation.
void CheckRayLandsAtItsBearing(const OmniCalibration& calib, const PanoramaOptions& opts,
                               double bearing, double elevation) {
  auto u = Unwrapper::Create(calib, opts);
  ASSERT_TRUE(u.ok()) << u.status().message();
  cv::Mat raw(calib.image_height_px, calib.image_width_px, CV_8UC3, cv::Scalar::all(0));
  const auto px = calib.Project({bearing, elevation});
  ASSERT_TRUE(px);
  cv::circle(raw, cv::Point2d(px->u, px->v), 3, cv::Scalar::all(255), cv::FILLED, cv::LINE_AA);
  cv::Mat pano;
  ASSERT_TRUE(u->Unwrap(raw, pano).ok());
  ASSERT_EQ(pano.type(), CV_8UC1);
  ASSERT_EQ(pano.cols, opts.width_px);
  // Intensity-weighted centroid, unwrapping x around the expected column.
  const PanoramaGeometry& g = u->geometry();
  const double x_expect = g.ColumnForBearing(bearing);
  double sw = 0, sx = 0, sy = 0;
  for (int y = 0; y < pano.rows; ++y) {
    for (int x = 0; x < pano.cols; ++x) {
      const double w = pano.at<uchar>(y, x);
      if (w < 64) continue;
      double dx = x - x_expect;
      if (dx > pano.cols / 2.0) dx -= pano.cols;
      if (dx < -pano.cols / 2.0) dx += pano.cols;
      sw += w;
      sx += w * dx;
      sy += w * y;
    }
  }
  ASSERT_GT(sw, 0) << "dot not found";
  const double found_bearing = g.BearingForColumn(x_expect + sx / sw);
  EXPECT_NEAR(WrapPi(found_bearing - bearing), 0.0, RadFromDeg(1.0)) << bearing;
  EXPECT_NEAR(g.ElevationForRow(sy / sw), elevation, RadFromDeg(1.0)) << elevation;
}

TEST(UnwrapperTest, KnownRaysLandAtTheirBearingAndElevation) {
  OmniCalibration calib;
  for (double b : {0.0, 0.7, kPi / 2, 2.9, -1.2, -kPi / 2})
    for (double e : {-0.3, 0.0, 0.4}) CheckRayLandsAtItsBearing(calib, {}, b, e);
}

TEST(UnwrapperTest, ConventionAndMirroredCalibrationStillAgree) {
  OmniCalibration calib;
  calib.image_direction = 1;
  calib.radius_grows_with_elevation = false;
  calib.model = OmniCalibration::MirrorModel::kPolynomial;
  calib.poly = {0.6, 0.5, -0.1};
  PanoramaOptions opts;
  opts.bearing_direction = 1;
  opts.bearing_offset_rad = 1.0;
  opts.width_px = 1024;
  for (double b : {0.0, 1.0, -2.0, 3.0}) CheckRayLandsAtItsBearing(calib, opts, b, 0.1);
}

TEST(UnwrapperTest, LandmarkOnPlusXIsAtBearingZeroColumnZero) {
  OmniCalibration calib;
  auto u = Unwrapper::Create(calib);
  ASSERT_TRUE(u.ok());
  // A landmark straight ahead (+x, elevation 0).
  EXPECT_NEAR(u->geometry().ColumnForBearing(0.0), 0.0, 1e-9);
  CheckRayLandsAtItsBearing(calib, {}, 0.0, 0.0);
}

TEST(UnwrapperTest, BadImagesGiveErrorsAndLeaveOutputAlone) {
  auto u = Unwrapper::Create(OmniCalibration{});
  ASSERT_TRUE(u.ok());
  cv::Mat out(3, 3, CV_8UC1, cv::Scalar(7));
  EXPECT_EQ(u->Unwrap(cv::Mat(), out).code(), EINVAL);
  EXPECT_EQ(u->Unwrap(cv::Mat(100, 100, CV_8UC3), out).code(), EINVAL);
  EXPECT_EQ(u->Unwrap(cv::Mat(480, 640, CV_32FC1), out).code(), EINVAL);
  EXPECT_EQ(out.rows, 3);
  EXPECT_EQ(out.at<uchar>(0, 0), 7);
  cv::Mat gray(480, 640, CV_8UC1, cv::Scalar(9));
  ASSERT_TRUE(u->Unwrap(gray, out).ok());
  EXPECT_EQ(out.cols, 720);
  EXPECT_EQ(out.rows, 180);
}

}  // namespace
}  // namespace omninav
