#include "nav/homing/waypoint_score.h"

#include <gtest/gtest.h>

#include <cmath>

#include "nav/vision/angles.h"

namespace omninav {
namespace {

TEST(WaypointScoreTest, UniformOverAllBinsIsLn256) {
  std::vector<double> b;
  for (int i = 0; i < 256 * 3; ++i) b.push_back(-kPi + kTwoPi * (i / 3 + 0.5) / 256);
  const WaypointScore s = ScoreWaypoint(b);
  EXPECT_NEAR(s.entropy, std::log(256.0), 1e-9);
  EXPECT_NEAR(s.max_entropy, 5.545, 1e-3);
  EXPECT_NEAR(s.threshold, 0.8 * std::log(256.0), 1e-12);
  EXPECT_TRUE(s.acceptable);
  EXPECT_TRUE(s.reason.empty());
  for (int c : s.histogram) EXPECT_EQ(c, 3);
}

TEST(WaypointScoreTest, OneBinIsZeroAndNotAcceptable) {
  std::vector<double> b(100, 0.3);
  const WaypointScore s = ScoreWaypoint(b);
  EXPECT_EQ(s.entropy, 0.0);
  EXPECT_FALSE(s.acceptable);
  EXPECT_FALSE(s.reason.empty());
  EXPECT_EQ(s.histogram[static_cast<size_t>(BearingBin(0.3, 256))], 100);
}

TEST(WaypointScoreTest, FortyMatchFloor) {
  std::vector<double> b;
  for (int i = 0; i < 39; ++i) b.push_back(-kPi + kTwoPi * (i + 0.5) / 39);
  WaypointScoreOptions o;
  o.threshold_fraction = 0.1;  // entropy alone would pass
  const WaypointScore s = ScoreWaypoint(b, o);
  EXPECT_NEAR(s.entropy, std::log(39.0), 1e-9);
  EXPECT_FALSE(s.acceptable);
  EXPECT_NE(s.reason.find("need 40"), std::string::npos);
}

TEST(WaypointScoreTest, EmptyAndNonFiniteInput) {
  const WaypointScore e = ScoreWaypoint({});
  EXPECT_EQ(e.entropy, 0.0);
  EXPECT_EQ(e.matches, 0u);
  EXPECT_FALSE(e.acceptable);
  std::vector<double> b = {NAN, INFINITY, 0.0};
  const WaypointScore s = ScoreWaypoint(b);
  EXPECT_EQ(s.matches, 1u);
  EXPECT_TRUE(std::isfinite(s.entropy));
}

TEST(WaypointScoreTest, BinsCoverTheCircle) {
  EXPECT_EQ(BearingBin(-kPi + 1e-9, 256), 0);
  EXPECT_EQ(BearingBin(kPi, 256), 0);  // pi wraps onto -pi's bin... wrap gives (-pi, pi]
  EXPECT_EQ(BearingBin(kPi - 1e-6, 256), 255);
  EXPECT_EQ(BearingBin(0.0, 256), 128);
}

}  // namespace
}  // namespace omninav
