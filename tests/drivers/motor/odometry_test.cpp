#include "drivers/motor/odometry.h"

#include <gtest/gtest.h>

#include <cmath>

namespace omninav::motor {
namespace {

using std::chrono::milliseconds;

WheelGeometry Geometry() {
  WheelGeometry g;
  g.wheel_radius_m = 0.1;
  g.track_m = 0.5;
  g.counts_per_rev = 4096;
  g.invert_left = false;
  g.invert_right = true;
  return g;
}

Timestamp Ms(int64_t ms) {
  return Timestamp{milliseconds(ms)};
}

TEST(Odometry, StraightLine) {
  OdometryIntegrator odo(Geometry());
  // One revolution of both wheels forward (the right drive counts backwards): 2*pi*0.1 m.
  for (int i = 0; i <= 100; ++i) odo.update(Ms(10 * i), 4096 * i / 100, -4096 * i / 100);
  const Odometry& o = odo.odometry();
  EXPECT_NEAR(o.x_m, 2 * M_PI * 0.1, 1e-3);
  EXPECT_NEAR(o.y_m, 0.0, 1e-9);
  EXPECT_NEAR(o.theta_rad, 0.0, 1e-9);
  EXPECT_NEAR(o.v_mps, 2 * M_PI * 0.1, 0.02);
  EXPECT_TRUE(o.valid);
  EXPECT_EQ(o.stamp, Ms(1000));
  EXPECT_EQ(o.updates, 101u);
}

TEST(Odometry, TurnInPlaceAndArc) {
  OdometryIntegrator odo(Geometry());
  // Left back, right forward by the same amount: pure rotation dth = 2*ds/track.
  for (int i = 0; i <= 50; ++i) odo.update(Ms(10 * i), -20 * i, -20 * i);
  const Odometry& o = odo.odometry();
  const double ds = 20.0 * 50 / 4096 * 2 * M_PI * 0.1;
  EXPECT_NEAR(o.theta_rad, 2 * ds / 0.5, 1e-9);
  EXPECT_NEAR(o.x_m, 0.0, 1e-9);
  EXPECT_NEAR(o.omega_radps, 2 * (20.0 / 4096 * 2 * M_PI * 0.1 / 0.01) / 0.5, 1e-6);

  // A quarter circle of radius R: the exact-arc update lands on (R, R).
  OdometryIntegrator arc(Geometry());
  const double R = 1.0, b = 0.5;
  const double s_l = (R - b / 2) * M_PI / 2, s_r = (R + b / 2) * M_PI / 2;
  const double cpm = 4096 / (2 * M_PI * 0.1);
  for (int i = 0; i <= 200; ++i)
    arc.update(Ms(10 * i), static_cast<int32_t>(std::lround(s_l * cpm * i / 200)),
               -static_cast<int32_t>(std::lround(s_r * cpm * i / 200)));
  EXPECT_NEAR(arc.odometry().x_m, R, 5e-3);
  EXPECT_NEAR(arc.odometry().y_m, R, 5e-3);
  EXPECT_NEAR(arc.odometry().theta_rad, M_PI / 2, 5e-3);
}

TEST(Odometry, EncoderWrapAroundIsInvisible) {
  OdometryIntegrator odo(Geometry());
  const int32_t start = INT32_MAX - 500;
  for (int i = 0; i <= 100; ++i) {
    const int32_t left = static_cast<int32_t>(static_cast<uint32_t>(start) + 20u * i);
    const int32_t right = static_cast<int32_t>(static_cast<uint32_t>(-start) - 20u * i);
    odo.update(Ms(10 * i), left, right);
  }
  EXPECT_NEAR(odo.odometry().left_wheel_rad, 2000.0 / 4096 * 2 * M_PI, 1e-9);
  EXPECT_NEAR(odo.odometry().right_wheel_rad, 2000.0 / 4096 * 2 * M_PI, 1e-9);
  EXPECT_NEAR(odo.odometry().theta_rad, 0.0, 1e-12);
  EXPECT_EQ(odo.odometry().rejected_jumps, 0u);
}

TEST(Odometry, ImpossibleJumpsAreRejectedAndRebased) {
  OdometryIntegrator odo(Geometry());
  odo.update(Ms(0), 1000, -1000);
  odo.update(Ms(10), 1010, -1010);
  const double x = odo.odometry().x_m;
  odo.update(Ms(20), 1010 - 200000, -1020);  // left drive restarted elsewhere
  EXPECT_EQ(odo.odometry().rejected_jumps, 1u);
  EXPECT_DOUBLE_EQ(odo.odometry().x_m, x);
  odo.update(Ms(30), 1010 - 200000 + 10, -1030);  // and goes on from the new base
  EXPECT_GT(odo.odometry().x_m, x);
  EXPECT_NEAR(odo.odometry().theta_rad, 0.0, 1e-12);
}

TEST(Odometry, RebaseForgetsTheOldCounter) {
  OdometryIntegrator odo(Geometry());
  odo.update(Ms(0), 5000, -5000);
  odo.update(Ms(10), 5010, -5010);
  odo.rebase_right();
  odo.update(Ms(20), 5020, 3);  // right restarted; this sample is only the new baseline
  odo.update(Ms(30), 5030, -7);
  EXPECT_EQ(odo.odometry().rejected_jumps, 0u);
  EXPECT_NEAR(odo.odometry().theta_rad, 0.0, 1e-12);
}

TEST(Odometry, StaleAndDuplicateStampsAreIgnored) {
  OdometryIntegrator odo(Geometry());
  odo.update(Ms(0), 0, 0);
  odo.update(Ms(10), 100, -100);
  const Odometry o = odo.odometry();
  odo.update(Ms(10), 200, -200);
  odo.update(Ms(5), 300, -300);
  EXPECT_EQ(odo.odometry().updates, o.updates);
  EXPECT_DOUBLE_EQ(odo.odometry().x_m, o.x_m);
}

TEST(Odometry, CovarianceGrowsWithTravelNotWithTime) {
  OdometryIntegrator odo(Geometry());
  for (int i = 0; i <= 100; ++i) odo.update(Ms(10 * i), 0, 0);
  EXPECT_EQ(odo.odometry().covariance[0], 0.0);
  for (int i = 101; i <= 200; ++i) odo.update(Ms(10 * i), 40 * (i - 100), -40 * (i - 100));
  const auto& c = odo.odometry().covariance;
  EXPECT_GT(c[0], 0.0);  // along-track
  EXPECT_GT(c[4], 0.0);  // cross-track grows through the heading uncertainty
  EXPECT_GT(c[8], 0.0);
  EXPECT_NEAR(c[1], c[3], 1e-15);  // symmetric
  EXPECT_NEAR(c[2], c[6], 1e-15);
}

TEST(Odometry, GeometryValidation) {
  WheelGeometry g = Geometry();
  EXPECT_TRUE(g.Validate().ok());
  g.track_m = -1;
  EXPECT_FALSE(g.Validate().ok());
  g = Geometry();
  g.counts_per_rev = 0;
  EXPECT_FALSE(g.Validate().ok());
}

}  // namespace
}  // namespace omninav::motor
