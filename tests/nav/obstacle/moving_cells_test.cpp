// LocalGrid's moving cells (GridParams::moving_window_s): a cell is moving when it becomes
// occupied where the floor was seen a moment before; a wall occupied from the first look is not.
// Rendered with the stereo test scene, the head looking straight ahead.
#include <gtest/gtest.h>

#include <cmath>

#include "nav/obstacle/local_grid.h"
#include "nav/obstacle/stereo_obstacles.h"
#include "tests/nav/obstacle/stereo_scene.h"

namespace omninav::obstacle {
namespace {

using testing::Floor;
using testing::Render;
using testing::TestCalibration;
using testing::TestMount;
using testing::WallX;

constexpr double kTilt = 0.35;
constexpr double kPanelX = 1.5;     // where someone steps in: a 0.4 m wide panel facing the robot
constexpr double kCupboardX = 1.2;  // a cupboard's front, 0.4 <= y <= 0.8, there all along

std::vector<testing::Rect> Room() {
  return {Floor(), WallX(3.0, 3.0, 2.0), testing::Rect{0, kCupboardX, {0, 0.4, 0}, {0, 0.8, 0.9}}};
}
std::vector<testing::Rect> RoomWithPanel() {
  std::vector<testing::Rect> scene = Room();
  scene.push_back(WallX(kPanelX, 0.2, 1.7));
  return scene;
}

struct Counts {
  int occupied = 0, moving = 0;
};

// Occupied and moving cells within 0.15 m of the line x = centre_x, y_lo <= y <= y_hi.
Counts CellsNear(const ObstacleSnapshot& g, double centre_x, double y_lo = -0.3,
                 double y_hi = 0.3) {
  Counts c;
  for (int iy = 0; iy < kSnapshotCells; ++iy) {
    for (int ix = 0; ix < kSnapshotCells; ++ix) {
      const double y = g.CellCentreY(iy);
      if (std::fabs(g.CellCentreX(ix) - centre_x) > 0.15 || y < y_lo || y > y_hi) continue;
      c.occupied += g.occupied(ix, iy);
      c.moving += g.moving(ix, iy);
      EXPECT_FALSE(g.moving(ix, iy) && !g.occupied(ix, iy)) << "moving but free";
    }
  }
  return c;
}

void See(StereoObstacleMapper& mapper, const std::vector<testing::Rect>& scene, double t0_s,
         int frames) {
  const HeadAngles ahead{0.0, kTilt};
  const auto seen = Render(scene, TestCalibration(), TestMount(), ahead);
  for (int i = 0; i < frames; ++i) {
    ASSERT_TRUE(
        mapper.ProcessDisparity(seen.disparity_px, ahead, Pose2{}, FromSeconds(t0_s + 0.25 * i))
            .ok());
  }
}

TEST(MovingCellsTest, SomeoneWhoStepsWhereTheFloorWasSeenIsMoving) {
  StereoObstacleMapper mapper(TestCalibration(), TestMount(), StereoObstacleParams{});
  See(mapper, Room(), 1.0, 4);
  ASSERT_EQ(CellsNear(mapper.Snapshot(), kPanelX).occupied, 0);
  See(mapper, RoomWithPanel(), 2.0, 3);
  const Counts panel = CellsNear(mapper.Snapshot(), kPanelX);
  EXPECT_GE(panel.occupied, 3);
  EXPECT_EQ(panel.moving, panel.occupied);
  // The cupboard was occupied from the first look: static.
  const Counts cupboard = CellsNear(mapper.Snapshot(), kCupboardX, 0.4, 0.8);
  EXPECT_GE(cupboard.occupied, 3);
  EXPECT_EQ(cupboard.moving, 0);
  // Gone again (walked off): the cells clear, and with them the mark.
  See(mapper, Room(), 3.0, 3);
  EXPECT_EQ(CellsNear(mapper.Snapshot(), kPanelX).occupied, 0);
  EXPECT_EQ(CellsNear(mapper.Snapshot(), kPanelX).moving, 0);
}

TEST(MovingCellsTest, WhatStandsThereFromTheFirstLookIsStatic) {
  StereoObstacleMapper mapper(TestCalibration(), TestMount(), StereoObstacleParams{});
  See(mapper, RoomWithPanel(), 1.0, 8);
  const Counts panel = CellsNear(mapper.Snapshot(), kPanelX);
  EXPECT_GE(panel.occupied, 3);
  EXPECT_EQ(panel.moving, 0);
}

TEST(MovingCellsTest, FloorSeenLongerAgoThanTheWindowDoesNotMakeItMoving) {
  StereoObstacleParams params;
  ASSERT_LT(params.grid.moving_window_s, 3.0);
  StereoObstacleMapper mapper(TestCalibration(), TestMount(), params);
  See(mapper, Room(), 1.0, 4);
  See(mapper, RoomWithPanel(), 5.0, 3);  // the head looked elsewhere for 3 s
  const Counts panel = CellsNear(mapper.Snapshot(), kPanelX);
  EXPECT_GE(panel.occupied, 3);
  EXPECT_EQ(panel.moving, 0);
}

// Odometry wanders by a centimetre and a few tenths of a degree, so a static face lands a cell
// nearer or farther now and then, and a ray that passed the face's cell in one frame hits it in
// the next. The face must stay static: floor counts as seen for moving cells only where every ray
// within a cell's width of it was clear a cell beyond (LocalGrid). Without that rule 4 cells of
// this scene become moving.
TEST(MovingCellsTest, AWallSeenFromAJitteringOdometryPoseIsStatic) {
  StereoObstacleMapper mapper(TestCalibration(), TestMount(), StereoObstacleParams{});
  const std::vector<testing::Rect> scene = {
      Floor(), testing::WallY(-0.5, 0.3, 3.0, 1.0),
      testing::Rect{0, kCupboardX, {0, 0.1, 0}, {0, 0.9, 0.9}}};
  for (int i = 0; i < 16; ++i) {
    const HeadAngles head{i % 2 ? -0.6 : 0.3, kTilt};
    const auto seen = Render(scene, TestCalibration(), TestMount(), head);
    // The robot stands still; its odometry wanders by up to 1 cm and 0.23 degrees.
    const Pose2 odom{0.01 * std::sin(1.7 * i), 0.01 * std::cos(2.3 * i), 0.004 * std::sin(3.1 * i)};
    ASSERT_TRUE(
        mapper.ProcessDisparity(seen.disparity_px, head, odom, FromSeconds(1.0 + 0.25 * i)).ok());
  }
  const ObstacleSnapshot g = mapper.Snapshot();
  int occupied = 0, moving = 0;
  for (int iy = 0; iy < kSnapshotCells; ++iy) {
    for (int ix = 0; ix < kSnapshotCells; ++ix) {
      occupied += g.occupied(ix, iy);
      moving += g.moving(ix, iy);
    }
  }
  EXPECT_GE(occupied, 20);
  EXPECT_EQ(moving, 0);
}

TEST(MovingCellsTest, AZeroWindowMarksNothing) {
  StereoObstacleParams params;
  params.grid.moving_window_s = 0;
  StereoObstacleMapper mapper(TestCalibration(), TestMount(), params);
  See(mapper, Room(), 1.0, 4);
  See(mapper, RoomWithPanel(), 2.0, 3);
  const Counts panel = CellsNear(mapper.Snapshot(), kPanelX);
  EXPECT_GE(panel.occupied, 3);
  EXPECT_EQ(panel.moving, 0);
}

}  // namespace
}  // namespace omninav::obstacle
