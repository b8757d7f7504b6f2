#include "drivers/camera/omni_calibration.h"

#include <gtest/gtest.h>

#include <cmath>

namespace omninav {
namespace {

TEST(OmniCalibrationTest, DefaultIsValid) {
  EXPECT_TRUE(OmniCalibration{}.Validate().ok());
}

TEST(OmniCalibrationTest, NoseIsUpAndLeftIsCounterClockwiseOnScreen) {
  OmniCalibration c;
  auto nose = c.Project({0.0, 0.0});
  ASSERT_TRUE(nose);
  EXPECT_NEAR(nose->u, c.center_x_px, 1e-9);
  EXPECT_LT(nose->v, c.center_y_px);       // up in the image
  auto left = c.Project({M_PI / 2, 0.0});  // robot's left (+y)
  ASSERT_TRUE(left);
  EXPECT_LT(left->u, c.center_x_px);  // left on screen: counter-clockwise seen from above
  EXPECT_NEAR(left->v, c.center_y_px, 1e-9);
}

TEST(OmniCalibrationTest, ProjectUnprojectRoundTrip) {
  for (auto model :
       {OmniCalibration::MirrorModel::kEquiangular, OmniCalibration::MirrorModel::kPolynomial}) {
    for (bool grows : {true, false}) {
      OmniCalibration c;
      c.model = model;
      c.poly = {0.6, 0.5, -0.1};
      c.radius_grows_with_elevation = grows;
      ASSERT_TRUE(c.Validate().ok());
      for (double b = -3.1; b < 3.1; b += 0.37) {
        for (double e = c.min_elevation_rad; e <= c.max_elevation_rad; e += 0.05) {
          auto px = c.Project({b, e});
          ASSERT_TRUE(px);
          auto ray = c.Unproject(*px);
          ASSERT_TRUE(ray);
          EXPECT_NEAR(ray->bearing_rad, b, 1e-6);
          EXPECT_NEAR(ray->elevation_rad, e, 1e-6);
        }
      }
    }
  }
}

TEST(OmniCalibrationTest, OutsideTheRingIsNoRay) {
  OmniCalibration c;
  EXPECT_FALSE(c.Unproject({c.center_x_px, c.center_y_px}));
  EXPECT_FALSE(c.Unproject({0, 0}));
  EXPECT_FALSE(c.Project({0.0, 1.2}));
}

TEST(OmniCalibrationTest, BadValuesNameTheField) {
  OmniCalibration c;
  c.outer_radius_px = 10;
  auto s = c.Validate();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("radius"), std::string::npos);
  c = {};
  c.model = OmniCalibration::MirrorModel::kPolynomial;
  c.poly = {1.5, 0.5, -1.0};  // sums to 1 but turns back near t = 1
  EXPECT_FALSE(c.Validate().ok());
}

}  // namespace
}  // namespace omninav
