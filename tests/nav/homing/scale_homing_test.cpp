#include "nav/homing/scale_homing.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/nav/homing/landmark_world.h"

namespace omninav {
namespace {

using testing::Observe;
using testing::RoomLandmarks;

const ScaleWeighting kAll[] = {ScaleWeighting::kDifference, ScaleWeighting::kLogRatio,
                               ScaleWeighting::kSign};

TEST(ScaleHomingTest, MovingTowardALandmarkGrowsItsScaleAndItsBearingOnPlusXIsZero) {
  const std::vector<testing::Landmark> one = {{3.0, 0.0}};
  auto at_home = Observe(one, 0, 0, 0, 0, 0);
  EXPECT_NEAR(at_home[0].bearing_rad, 0.0, 1e-12);  // on +x: bearing 0
  auto closer = Observe(one, 1.0, 0, 0, 0, 0);
  EXPECT_GT(closer[0].scale, closer[0].ref_scale);
  // Closer than home to the landmark straight ahead: back away (v_x < 0).
  ScaleHomingOptions o;
  o.min_correspondences = 1;
  for (ScaleWeighting w : kAll) {
    o.weighting = w;
    auto h = ScaleHoming(closer, o);
    ASSERT_TRUE(h.ok());
    EXPECT_LT(h->vx, 0);
    EXPECT_NEAR(h->vy, 0, 1e-9);
  }
}

TEST(ScaleHomingTest, AtTheGoalTheVectorIsZero) {
  const auto lms = RoomLandmarks(40);
  for (ScaleWeighting w : kAll) {
    ScaleHomingOptions o;
    o.weighting = w;
    auto h = ScaleHoming(Observe(lms, 0.5, -0.3, 0, 0.5, -0.3), o);
    ASSERT_TRUE(h.ok());
    EXPECT_NEAR(h->norm(), 0.0, 1e-9);
    EXPECT_FALSE(h->rotation_rad.has_value());  // Eq. 1 gives no rotation
  }
}

TEST(ScaleHomingTest, ADisplacementGivesACommandBackTowardTheGoal) {
  const auto lms = RoomLandmarks(80);
  for (ScaleWeighting w : kAll) {
    ScaleHomingOptions o;
    o.weighting = w;
    for (double a = -3.0; a < 3.2; a += 0.5) {
      for (double dist : {0.05, 0.3, 1.0}) {
        const double dx = dist * std::cos(a), dy = dist * std::sin(a);
        for (double heading : {0.0, 1.3}) {
          auto h = ScaleHoming(Observe(lms, dx, dy, heading, 0, 0), o);
          ASSERT_TRUE(h.ok());
          // Rotate the robot-frame command into the world and check v . delta < 0.
          const double wx = std::cos(heading) * h->vx - std::sin(heading) * h->vy;
          const double wy = std::sin(heading) * h->vx + std::cos(heading) * h->vy;
          EXPECT_LT(wx * dx + wy * dy, 0) << static_cast<int>(w) << " a=" << a << " d=" << dist;
          EXPECT_GT(h->confidence, 0.0);
          EXPECT_LE(h->confidence, 1.0);
        }
      }
    }
  }
}

TEST(ScaleHomingTest, AnOctaveConfusionCannotDominate) {
  const auto lms = RoomLandmarks(60);
  auto pairs = Observe(lms, 0.4, 0.0, 0, 0, 0);  // home is toward -x
  // One wrong match: a landmark behind appears 32x bigger (five octaves off).
  pairs[0].bearing_rad = kPi;
  pairs[0].scale = pairs[0].ref_scale * 32;
  for (ScaleWeighting w : kAll) {
    ScaleHomingOptions o;
    o.weighting = w;
    auto h = ScaleHoming(pairs, o);
    ASSERT_TRUE(h.ok());
    EXPECT_LT(h->vx, 0);
    EXPECT_LT(std::abs(WrapPi(h->direction_rad() - kPi)), RadFromDeg(20));
  }
}

TEST(ScaleChangeTest, ElevationsOffTheHorizonElseSiftSizes) {
  Correspondence p;
  p.scale = 12;
  p.ref_scale = 10;  // sizes say 1.2x nearer
  p.elevation_rad = 0.30;
  p.ref_elevation_rad = 0.20;  // elevations say tan(0.3) / tan(0.2) nearer
  const ScaleChangeOptions sizes_only{0.0, 1.0}, elev{0.08, 1.0};
  EXPECT_NEAR(LogScaleChange(p, sizes_only), std::log(1.2), 1e-12);
  EXPECT_NEAR(LogScaleChange(p, elev), std::log(std::tan(0.3) / std::tan(0.2)), 1e-12);
  // Below the horizon too: a floor-level landmark looks further down as the robot nears it.
  p.elevation_rad = -0.30;
  p.ref_elevation_rad = -0.20;
  EXPECT_NEAR(LogScaleChange(p, elev), std::log(std::tan(0.3) / std::tan(0.2)), 1e-12);
  // Near the horizon, or across it: the sizes decide.
  p.ref_elevation_rad = 0.05;
  EXPECT_NEAR(LogScaleChange(p, elev), std::log(1.2), 1e-12);
  p.ref_elevation_rad = 0.25;  // -0.30 now, +0.25 then: crossed
  EXPECT_NEAR(LogScaleChange(p, elev), std::log(1.2), 1e-12);
  // Clamped to the octave limit; unusable values give 0, never NaN.
  p.scale = 100;
  EXPECT_NEAR(LogScaleChange(p, sizes_only), std::log(2.0), 1e-12);
  p.scale = std::nan("");
  EXPECT_EQ(LogScaleChange(p, sizes_only), 0.0);
  p.scale = 0;
  EXPECT_EQ(LogScaleChange(p, sizes_only), 0.0);
}

TEST(ScaleHomingTest, TooFewCorrespondencesIsADefinedError) {
  std::vector<Correspondence> none;
  auto h = ScaleHoming(none);
  ASSERT_FALSE(h.ok());
  EXPECT_EQ(h.status().code(), ENODATA);
  std::vector<Correspondence> bad(5);  // zero scales: unusable, never NaN
  EXPECT_FALSE(ScaleHoming(bad).ok());
  ScaleHomingOptions o;
  o.gain = -1;
  EXPECT_EQ(ScaleHoming(none, o).status().code(), EINVAL);
}

}  // namespace
}  // namespace omninav
