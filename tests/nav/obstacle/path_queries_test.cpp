// Queries on the obstacle snapshot: corridor distance along straight and curved paths, sector
// ranges, contour following, avoidance side, speed scaling and the pan target.
#include "nav/obstacle/path_queries.h"

#include <gtest/gtest.h>

namespace omninav::obstacle {
namespace {

// An empty 4 x 4 m grid centred on the odometry origin.
ObstacleSnapshot EmptyGrid() {
  ObstacleSnapshot g;
  g.valid = true;
  g.cell_m = 0.05f;
  g.origin_x_m = -2.0f;
  g.origin_y_m = -2.0f;
  return g;
}
void Mark(ObstacleSnapshot& g, double x, double y) {
  const int ix = static_cast<int>(std::floor((x - g.origin_x_m) / g.cell_m));
  const int iy = static_cast<int>(std::floor((y - g.origin_y_m) / g.cell_m));
  if (!g.occupied(ix, iy)) ++g.occupied_count;
  g.set(ix, iy, true);
}
// A wall segment x = x0 for y in [y0, y1].
void Wall(ObstacleSnapshot& g, double x0, double y0, double y1) {
  for (double y = y0; y <= y1; y += 0.025) Mark(g, x0, y);
}

TEST(PathQueriesTest, OccupiedCellsInDiscCountsCellCentresWithinTheRadius) {
  ObstacleSnapshot g = EmptyGrid();
  Wall(g, 1.0, -0.5, 0.5);  // one column of cells at x ~ 1.0
  EXPECT_EQ(OccupiedCellsInDisc(g, 0.0, 0.0, 0.9), 0);
  EXPECT_EQ(OccupiedCellsInDisc(g, 1.0, 0.0, 0.6), static_cast<int>(g.occupied_count));
  EXPECT_EQ(OccupiedCellsInDisc(g, 1.0, 0.0, 0.6, 1), 1);  // stops at the first
  // A disc smaller than a cell around one cell's centre holds that cell only.
  const int ix = static_cast<int>(std::floor((1.0 - g.origin_x_m) / g.cell_m));
  const int iy = static_cast<int>(std::floor((0.0 - g.origin_y_m) / g.cell_m));
  ASSERT_TRUE(g.occupied(ix, iy));
  EXPECT_EQ(OccupiedCellsInDisc(g, g.CellCentreX(ix), g.CellCentreY(iy), 0.01), 1);
}

TEST(PathQueriesTest, StraightCorridorFindsTheWall) {
  ObstacleSnapshot g = EmptyGrid();
  Wall(g, 1.0, -0.5, 0.5);
  const double d = DistanceAlongArc(g, Pose2{0, 0, 0}, 0.3, 0.0, 0.3, 1.5);
  EXPECT_NEAR(d, 1.0, 0.05);
  // Facing away, or the wall beyond the look-ahead: clear.
  EXPECT_EQ(DistanceAlongArc(g, Pose2{0, 0, M_PI}, 0.3, 0.0, 0.3, 1.5), kNoObstacle);
  EXPECT_EQ(DistanceAlongArc(g, Pose2{0, 0, 0}, 0.3, 0.0, 0.3, 0.8), kNoObstacle);
  // Reversing toward it.
  EXPECT_NEAR(DistanceAlongArc(g, Pose2{0, 0, M_PI}, -0.3, 0.0, 0.3, 1.5), 1.0, 0.05);
}

TEST(PathQueriesTest, CorridorWidthMatters) {
  ObstacleSnapshot g = EmptyGrid();
  Mark(g, 1.0, 0.4);  // a post 0.4 m left of the straight path
  EXPECT_EQ(DistanceAlongArc(g, Pose2{0, 0, 0}, 0.3, 0.0, 0.3, 1.5), kNoObstacle);
  EXPECT_NEAR(DistanceAlongArc(g, Pose2{0, 0, 0}, 0.3, 0.0, 0.45, 1.5), 1.0, 0.06);
}

TEST(PathQueriesTest, CurvedPathMissesOrHits) {
  ObstacleSnapshot g = EmptyGrid();
  Wall(g, 1.0, -0.3, 0.3);
  // A hard left turn (radius 0.5 m) never reaches x = 1 ...
  EXPECT_EQ(DistanceAlongArc(g, Pose2{0, 0, 0}, 0.3, 0.6, 0.2, 1.5), kNoObstacle);
  // ... and a wall on the arc is found: centre (0, 1), radius 1 passes (1, 1).
  ObstacleSnapshot g2 = EmptyGrid();
  Mark(g2, 1.0, 1.0);
  const double d = DistanceAlongArc(g2, Pose2{0, 0, 0}, 0.3, 0.3, 0.2, 2.0);
  EXPECT_NEAR(d, M_PI / 2, 0.08);  // the centre reaches it after a quarter circle
}

TEST(PathQueriesTest, TurningInPlaceChecksTheFootprint) {
  ObstacleSnapshot g = EmptyGrid();
  EXPECT_EQ(DistanceAlongArc(g, Pose2{}, 0.0, 1.0, 0.3, 1.5), kNoObstacle);
  Mark(g, 0.2, 0.0);
  EXPECT_EQ(DistanceAlongArc(g, Pose2{}, 0.0, 1.0, 0.3, 1.5), 0.0);
}

TEST(PathQueriesTest, NearestInSector) {
  ObstacleSnapshot g = EmptyGrid();
  Mark(g, 0.0, 0.7);   // left, 0.7 m
  Mark(g, 0.0, -1.0);  // right, 1.0 m
  const Pose2 r{0, 0, 0};
  EXPECT_NEAR(NearestInSector(g, r, 0.5, 2.5, 2.0), 0.7, 0.05);
  EXPECT_NEAR(NearestInSector(g, r, -2.5, -0.5, 2.0), 1.0, 0.05);
  EXPECT_EQ(NearestInSector(g, r, -0.5, 0.5, 2.0), kNoObstacle);
  EXPECT_EQ(NearestInSector(g, r, 0.5, 2.5, 0.5), kNoObstacle);  // beyond max range
  // Rotated robot: what was on the left is now ahead.
  EXPECT_NEAR(NearestInSector(g, Pose2{0, 0, M_PI / 2}, -0.5, 0.5, 2.0), 0.7, 0.05);
}

TEST(PathQueriesTest, ContourFollowingKeepsTheDistance) {
  ContourParams p;
  // Wall along y = 0.8 on the robot's left (robot facing +x): too far -> turn left toward it.
  ObstacleSnapshot g = EmptyGrid();
  for (double x = -1.0; x <= 1.5; x += 0.025) Mark(g, x, 0.8);
  Twist t = ContourFollowCommand(g, Pose2{}, +1, p);
  EXPECT_GT(t.v_mps, 0);
  EXPECT_GT(t.w_radps, 0);
  // Too close (0.3 m) -> turn right, away from it.
  ObstacleSnapshot g2 = EmptyGrid();
  for (double x = -1.0; x <= 1.5; x += 0.025) Mark(g2, x, 0.3);
  t = ContourFollowCommand(g2, Pose2{}, +1, p);
  EXPECT_LT(t.w_radps, 0);
  // Blocked ahead -> turn away from the followed side, in place.
  ObstacleSnapshot g3 = EmptyGrid();
  Wall(g3, 0.3, -0.3, 0.3);
  t = ContourFollowCommand(g3, Pose2{}, +1, p);
  EXPECT_EQ(t.v_mps, 0);
  EXPECT_LT(t.w_radps, 0);
  t = ContourFollowCommand(g3, Pose2{}, -1, p);
  EXPECT_GT(t.w_radps, 0);
  // Lost the contour -> curve toward the side.
  t = ContourFollowCommand(EmptyGrid(), Pose2{}, -1, p);
  EXPECT_GT(t.v_mps, 0);
  EXPECT_LT(t.w_radps, 0);
}

TEST(PathQueriesTest, NearestFreeTurnRateBendsTheLeastThatFreesTheCorridor) {
  constexpr double kHalfWidth = 0.30;  // robot radius + margin
  // A wall piece ahead and to the left: straight is blocked, bending right frees it.
  ObstacleSnapshot g = EmptyGrid();
  for (double y = 0.22; y <= 0.6; y += 0.025) Mark(g, 0.6, y);
  ASSERT_LT(DistanceAlongArc(g, Pose2{}, 0.3, 0.0, kHalfWidth, 0.75), 0.75);
  const double w = NearestFreeTurnRate(g, Pose2{}, 0.3, 0.0, -0.4, 0.4, kHalfWidth, 0.75);
  ASSERT_FALSE(std::isnan(w));
  EXPECT_LT(w, 0);  // to the right, away from the wall piece
  EXPECT_EQ(DistanceAlongArc(g, Pose2{}, 0.3, w, kHalfWidth, 0.75), kNoObstacle);
  // The least bend: 0.1 rad/s less is still blocked.
  EXPECT_LT(DistanceAlongArc(g, Pose2{}, 0.3, w + 0.1, kHalfWidth, 0.75), 0.75);
  // Already free: the desired rate itself.
  EXPECT_EQ(NearestFreeTurnRate(EmptyGrid(), Pose2{}, 0.3, 0.2, -0.4, 0.4, kHalfWidth, 0.75), 0.2);
  // A wall across the whole way: nothing in range is free.
  ObstacleSnapshot wall = EmptyGrid();
  Wall(wall, 0.5, -1.5, 1.5);
  EXPECT_TRUE(
      std::isnan(NearestFreeTurnRate(wall, Pose2{}, 0.3, 0.0, -0.4, 0.4, kHalfWidth, 0.75)));
}

TEST(PathQueriesTest, AvoidanceSidePicksTheOpenSide) {
  // A wall ahead that extends far to the left: pass on the right, obstacle kept on the left.
  ObstacleSnapshot g = EmptyGrid();
  Wall(g, 0.7, -0.2, 1.8);
  EXPECT_EQ(ChooseAvoidanceSide(g, Pose2{}, 0.0, 0.3, 1.5), +1);
  ObstacleSnapshot g2 = EmptyGrid();
  Wall(g2, 0.7, -1.8, 0.2);
  EXPECT_EQ(ChooseAvoidanceSide(g2, Pose2{}, 0.0, 0.3, 1.5), -1);
  // Symmetric: pass on the target's side.
  ObstacleSnapshot g3 = EmptyGrid();
  Wall(g3, 0.7, -0.3, 0.3);
  EXPECT_EQ(ChooseAvoidanceSide(g3, Pose2{}, +0.5, 0.3, 1.5), -1);
  EXPECT_EQ(ChooseAvoidanceSide(g3, Pose2{}, -0.5, 0.3, 1.5), +1);
}

TEST(PathQueriesTest, SpeedScale) {
  EXPECT_EQ(SpeedScaleForClearance(0.2, 0.35, 1.2), 0.0);
  EXPECT_EQ(SpeedScaleForClearance(0.35, 0.35, 1.2), 0.0);
  EXPECT_NEAR(SpeedScaleForClearance(0.775, 0.35, 1.2), 0.5, 1e-9);
  EXPECT_EQ(SpeedScaleForClearance(5.0, 0.35, 1.2), 1.0);
  EXPECT_EQ(SpeedScaleForClearance(kNoObstacle, 0.35, 1.2), 1.0);
}

TEST(PathQueriesTest, PanLooksWhereTheRobotGoes) {
  EXPECT_EQ(DesiredPanRad(0, 0, 1.0, 1.2), 0.0);
  EXPECT_EQ(DesiredPanRad(0.3, 0, 1.0, 1.2), 0.0);
  EXPECT_NEAR(DesiredPanRad(0.3, 0.5, 1.0, 1.2), 0.25, 1e-9);  // chord angle = w T / 2
  EXPECT_NEAR(DesiredPanRad(0.3, -0.5, 1.0, 1.2), -0.25, 1e-9);
  EXPECT_NEAR(DesiredPanRad(0.0, 0.8, 1.0, 1.2), 0.8, 1e-9);  // turning in place
  EXPECT_EQ(DesiredPanRad(0.0, 3.0, 1.0, 1.2), 1.2);          // clamped
  EXPECT_EQ(DesiredPanRad(-0.2, 0.3, 1.0, 1.2), 0.0);         // reversing
}

TEST(PathQueriesTest, WrapAndCompose) {
  EXPECT_NEAR(WrapAngle(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(WrapAngle(-M_PI), M_PI, 1e-12);
  const Pose2 a{1, 2, 0.7}, b{-0.3, 0.4, -1.1};
  const Pose2 c = Compose(Inverse(a), Compose(a, b));
  EXPECT_NEAR(c.x_m, b.x_m, 1e-12);
  EXPECT_NEAR(c.y_m, b.y_m, 1e-12);
  EXPECT_NEAR(c.theta_rad, b.theta_rad, 1e-12);
}

}  // namespace
}  // namespace omninav::obstacle
