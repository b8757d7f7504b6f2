#include "nav/homing/ibvs_homing.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/nav/homing/landmark_world.h"

namespace omninav {
namespace {

using testing::Observe;
using testing::RoomLandmarks;

TEST(IbvsHomingTest, InteractionRowsMatchFiniteDifferences) {
  // Moving by a small (dx, dy) changes ln s and b as L predicts for a landmark at range d.
  const std::vector<testing::Landmark> one = {{2.0, 1.0}};
  const double d = std::hypot(2.0, 1.0), eps = 1e-4;
  auto base = Observe(one, 0, 0, 0, 0, 0)[0];
  auto mx = Observe(one, eps, 0, 0, 0, 0)[0];
  auto my = Observe(one, 0, eps, 0, 0, 0)[0];
  auto rot = Observe(one, 0, 0, eps, 0, 0)[0];
  const double b = base.bearing_rad;
  EXPECT_NEAR((std::log(mx.scale) - std::log(base.scale)) / eps, std::cos(b) / d, 1e-3);
  EXPECT_NEAR((std::log(my.scale) - std::log(base.scale)) / eps, std::sin(b) / d, 1e-3);
  EXPECT_NEAR((mx.bearing_rad - b) / eps, std::sin(b) / d, 1e-3);
  EXPECT_NEAR((my.bearing_rad - b) / eps, -std::cos(b) / d, 1e-3);
  EXPECT_NEAR((rot.bearing_rad - b) / eps, -1.0, 1e-3);
}

TEST(IbvsHomingTest, AtTheGoalTheCommandIsZero) {
  auto h = IbvsHoming(Observe(RoomLandmarks(40), 0.2, 0.1, 0.0, 0.2, 0.1));
  ASSERT_TRUE(h.ok());
  EXPECT_NEAR(h->norm(), 0.0, 1e-9);
  ASSERT_TRUE(h->rotation_rad.has_value());
  EXPECT_NEAR(*h->rotation_rad, 0.0, 1e-9);
}

TEST(IbvsHomingTest, ADisplacementGivesACommandBackTowardTheGoal) {
  const auto lms = RoomLandmarks(80);
  for (double a = -3.0; a < 3.2; a += 0.5) {
    for (double dist : {0.05, 0.3, 1.0}) {
      const double dx = dist * std::cos(a), dy = dist * std::sin(a);
      auto h = IbvsHoming(Observe(lms, dx, dy, 0, 0, 0));
      ASSERT_TRUE(h.ok());
      EXPECT_LT(h->vx * dx + h->vy * dy, 0) << "a=" << a << " d=" << dist;
      EXPECT_LT(std::abs(WrapPi(h->direction_rad() - std::atan2(-dy, -dx))), RadFromDeg(30));
    }
  }
}

TEST(IbvsHomingTest, RecoversTheRotationWithAndWithoutAPrior) {
  const auto lms = RoomLandmarks(80);
  const double heading = 0.25;
  auto h = IbvsHoming(Observe(lms, 0.3, -0.2, heading, 0, 0));
  ASSERT_TRUE(h.ok());
  EXPECT_NEAR(*h->rotation_rad, heading, 0.05);
  // A large turn with the rejection's estimate as prior: still the right rotation and direction.
  const double big = 2.5;
  auto g = IbvsHoming(Observe(lms, 0.3, -0.2, big, 0, 0), {}, big + 0.03);
  ASSERT_TRUE(g.ok());
  EXPECT_NEAR(*g->rotation_rad, big, 0.05);
  const double wx = std::cos(big) * g->vx - std::sin(big) * g->vy;
  const double wy = std::sin(big) * g->vx + std::cos(big) * g->vy;
  EXPECT_LT(wx * 0.3 + wy * -0.2, 0);
}

TEST(IbvsHomingTest, BadInputIsADefinedError) {
  std::vector<Correspondence> none;
  EXPECT_EQ(IbvsHoming(none).status().code(), ENODATA);
  IbvsOptions o;
  o.assumed_range_m = 0;
  EXPECT_EQ(IbvsHoming(none, o).status().code(), EINVAL);
  auto pairs = Observe(RoomLandmarks(10), 0.1, 0, 0, 0, 0);
  EXPECT_EQ(IbvsHoming(pairs, {}, std::nan("")).status().code(), EINVAL);
  for (auto& p : pairs) p.scale = 0;
  EXPECT_EQ(IbvsHoming(pairs).status().code(), ENODATA);
}

}  // namespace
}  // namespace omninav
