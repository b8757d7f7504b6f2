// LocalGrid's free-space clearing at the edge of the view. A wall's end seen at the view's edge
// holds few points per frame, and the ray through its cell's centre can pass the end into the
// room behind. Session 16 suspected this cleared a door jamb's end in the apartment roam; these
// rendered cases (and a sweep of edge angles and wall orientations at the roam's 320 px, made
// while looking for it) show the clearing keeps the end, and a replay with every clearing near
// the end printed showed none, so that contact has another cause. The tests pin the behaviour:
// the end stays at the edge, and clears when the whole cell is seen through.
#include "nav/obstacle/local_grid.h"

#include <gtest/gtest.h>

#include <cmath>

#include "nav/obstacle/stereo_obstacles.h"
#include "tests/nav/obstacle/stereo_scene.h"

namespace omninav::obstacle {
namespace {

using testing::Floor;
using testing::Render;
using testing::TestCalibration;
using testing::TestMount;

constexpr double kTilt = 0.35;
constexpr double kEndX = 1.0, kWallY = -0.5;  // the jamb runs along y = -0.5 and ends at x = 1.0

// The jamb (0.3 <= x <= 1.0 on y = -0.5), the room behind it, and the floor.
std::vector<testing::Rect> JambScene() {
  return {Floor(), testing::WallY(kWallY, 0.3, kEndX, 2.0), testing::WallX(3.0, 3.0, 2.0)};
}

// Occupied cells within 0.08 m of the jamb's end.
int CellsAtTheEnd(const ObstacleSnapshot& g) {
  int n = 0;
  for (int iy = 0; iy < kSnapshotCells; ++iy)
    for (int ix = 0; ix < kSnapshotCells; ++ix)
      if (g.occupied(ix, iy) &&
          std::hypot(g.CellCentreX(ix) - kEndX, g.CellCentreY(iy) - kWallY) < 0.08)
        ++n;
  return n;
}

// Pan that puts the jamb's end `off_axis_rad` from the optical axis (negative: right of it).
double PanFor(double off_axis_rad) {
  const StereoHeadMount m = TestMount();
  return std::atan2(kWallY, kEndX - m.pan_axis_x_m) - off_axis_rad;
}

// Four frames looking squarely at the jamb's end, from t = 1 s: the end is in the grid.
void SeeTheEndSquarely(StereoObstacleMapper& mapper) {
  const HeadAngles squarely{PanFor(0), kTilt};
  const auto seen = Render(JambScene(), TestCalibration(), TestMount(), squarely);
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(
        mapper.ProcessDisparity(seen.disparity_px, squarely, Pose2{}, FromSeconds(1 + 0.1 * i))
            .ok());
  }
}

TEST(LocalGridTest, AWallsEndAtTheEdgeOfTheViewIsNotClearedAsSeenThrough) {
  StereoObstacleMapper mapper(TestCalibration(), TestMount(), StereoObstacleParams{});
  const double half = std::atan2(0.5 * TestCalibration().width_px, TestCalibration().fx_px);
  SeeTheEndSquarely(mapper);
  const int before = CellsAtTheEnd(mapper.Snapshot());
  ASSERT_GE(before, 2);
  // The head turns away until the end is a degree inside the view's right edge: only a sliver
  // of it is in the frames, and the rays beside it reach the far wall.
  const HeadAngles edge{PanFor(-(half - 0.02)), kTilt};
  const auto sliver = Render(JambScene(), TestCalibration(), TestMount(), edge);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(
        mapper.ProcessDisparity(sliver.disparity_px, edge, Pose2{}, FromSeconds(1.5 + 0.1 * i))
            .ok());
  }
  // 0.4 s of decay (tau 4 s) takes evidence 4 to 3.6: still there, all of it.
  EXPECT_EQ(CellsAtTheEnd(mapper.Snapshot()), before);
}

TEST(LocalGridTest, ACellSeenThroughAcrossItsWholeWidthIsCleared) {
  // The same end, then the jamb is gone (a door swung away) and the head looks squarely at
  // where it was: the cells are seen through in every direction they span, and clear.
  StereoObstacleMapper mapper(TestCalibration(), TestMount(), StereoObstacleParams{});
  SeeTheEndSquarely(mapper);
  const HeadAngles squarely{PanFor(0), kTilt};
  const auto gone =
      Render({Floor(), testing::WallX(3.0, 3.0, 2.0)}, TestCalibration(), TestMount(), squarely);
  ASSERT_GE(CellsAtTheEnd(mapper.Snapshot()), 2);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(
        mapper.ProcessDisparity(gone.disparity_px, squarely, Pose2{}, FromSeconds(2 + 0.1 * i))
            .ok());
  }
  EXPECT_EQ(CellsAtTheEnd(mapper.Snapshot()), 0);
}

}  // namespace
}  // namespace omninav::obstacle
