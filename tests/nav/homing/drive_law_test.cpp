#include "nav/homing/drive_law.h"

#include <gtest/gtest.h>

#include <cmath>

namespace omninav {
namespace {

TEST(DriveLawTest, ZeroVectorStandsStill) {
  auto c = DriveLaw(0, 0);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->v_mps, 0.0);
  EXPECT_EQ(c->omega_radps, 0.0);
}

TEST(DriveLawTest, AheadDrivesStraightLeftTurnsLeftBehindTurnsFirst) {
  DriveLawOptions o;
  o.max_speed_mps = 10;
  auto ahead = DriveLaw(0.2, 0, o);
  ASSERT_TRUE(ahead.ok());
  EXPECT_NEAR(ahead->v_mps, 0.2, 1e-12);
  EXPECT_EQ(ahead->omega_radps, 0.0);
  auto left = DriveLaw(0.1, 0.1, o);
  ASSERT_TRUE(left.ok());
  EXPECT_GT(left->omega_radps, 0);
  EXPECT_NEAR(left->alpha_rad, M_PI / 4, 1e-12);
  EXPECT_NEAR(left->v_mps, std::exp(o.k_alpha * M_PI * M_PI / 16) * std::hypot(0.1, 0.1), 1e-12);
  auto right = DriveLaw(0.1, -0.1, o);
  EXPECT_LT(right->omega_radps, 0);
  auto behind = DriveLaw(-0.2, 1e-3, o);
  ASSERT_TRUE(behind.ok());
  EXPECT_LT(behind->v_mps, 0.01 * 0.2);  // nearly no forward speed with the target behind
  EXPECT_GT(behind->v_mps, 0);
  EXPECT_NEAR(std::abs(behind->omega_radps), o.max_angular_radps, 1e-12);  // clamped turn
}

TEST(DriveLawTest, OutputsAreClamped) {
  auto c = DriveLaw(100, 0);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->v_mps, DriveLawOptions{}.max_speed_mps);
}

TEST(DriveLawTest, BadInputIsAnError) {
  EXPECT_FALSE(DriveLaw(std::nan(""), 0).ok());
  EXPECT_FALSE(DriveLaw(0, INFINITY).ok());
  DriveLawOptions o;
  o.k_alpha = 0.5;  // must be negative
  EXPECT_FALSE(DriveLaw(1, 0, o).ok());
  o = {};
  o.k_omega_per_s = 0;
  EXPECT_FALSE(DriveLaw(1, 0, o).ok());
}

}  // namespace
}  // namespace omninav
