// Stereo -> grid: a wall at a known distance lands in the right cells (from ground-truth
// disparity and from SGBM on a rendered textured pair), the floor and what is above the robot
// do not count, the head's pan registers points, evidence decays and is cleared when seen
// through, and obstacle-ahead detection turns on and off.
#include "nav/obstacle/stereo_obstacles.h"

#include <gtest/gtest.h>

#include <cmath>

#include "nav/obstacle/path_queries.h"
#include "tests/nav/obstacle/stereo_scene.h"

namespace omninav::obstacle {
namespace {

using testing::Floor;
using testing::Render;
using testing::TestCalibration;
using testing::TestMount;

constexpr double kTilt = 0.35;  // 20 degrees down: the floor from ~1.7 m on is in view

struct Extent {
  int count = 0;
  double min_x = 1e9, max_x = -1e9, min_y = 1e9, max_y = -1e9;
};
Extent Occupied(const ObstacleSnapshot& g) {
  Extent e;
  for (int iy = 0; iy < kSnapshotCells; ++iy)
    for (int ix = 0; ix < kSnapshotCells; ++ix)
      if (g.occupied(ix, iy)) {
        ++e.count;
        e.min_x = std::min(e.min_x, g.CellCentreX(ix));
        e.max_x = std::max(e.max_x, g.CellCentreX(ix));
        e.min_y = std::min(e.min_y, g.CellCentreY(iy));
        e.max_y = std::max(e.max_y, g.CellCentreY(iy));
      }
  return e;
}

StereoObstacleMapper MakeMapper() {
  return StereoObstacleMapper(TestCalibration(), TestMount(), StereoObstacleParams{});
}

TEST(StereoObstaclesTest, GeometryIsConsistent) {
  const StereoHeadMount m = TestMount();
  // Straight ahead at zero pan/tilt: camera z maps to robot x.
  Point3 p = CameraToRobot(0, 0, 2.0, m, HeadAngles{});
  EXPECT_NEAR(p.x, 0.1 + 0.05 + 2.0, 1e-5);
  EXPECT_NEAR(p.y, 0.06, 1e-5);
  EXPECT_NEAR(p.z, 0.8, 1e-5);
  // Camera x (right) is robot -y; camera y (down) is robot -z.
  p = CameraToRobot(1.0, 1.0, 0.0, m, HeadAngles{});
  EXPECT_NEAR(p.y, 0.06 - 1.0, 1e-5);
  EXPECT_NEAR(p.z, 0.8 - 1.0, 1e-5);
  // Pan left 90 degrees: ahead becomes +y. Tilt down: ahead goes lower.
  p = CameraToRobot(0, 0, 1.0, m, HeadAngles{M_PI / 2, 0});
  EXPECT_NEAR(p.x, 0.1 - 0.06, 1e-5);
  EXPECT_NEAR(p.y, 1.05, 1e-5);
  p = CameraToRobot(0, 0, 1.0, m, HeadAngles{0, 0.3});
  EXPECT_LT(p.z, 0.8);
  EXPECT_NEAR(p.z, 0.8 - 1.05 * std::sin(0.3), 1e-5);
}

TEST(StereoObstaclesTest, WallFromGroundTruthDisparityLandsAtItsDistance) {
  for (double d : {0.8, 1.2, 1.8}) {  // the grid reaches 2 m either side
    SCOPED_TRACE(d);
    const HeadAngles head{0, kTilt};
    const auto r =
        Render({Floor(), testing::WallX(d, 0.6, 0.9)}, TestCalibration(), TestMount(), head);
    auto mapper = MakeMapper();
    ASSERT_TRUE(mapper.ProcessDisparity(r.disparity_px, head, Pose2{}, FromSeconds(1)).ok());
    const Extent e = Occupied(mapper.Snapshot());
    ASSERT_GT(e.count, 10);
    EXPECT_GE(e.min_x, d - 0.051);  // the wall's face: within a cell
    EXPECT_LE(e.max_x, d + 0.051);
    EXPECT_GE(e.min_y, -0.65);
    EXPECT_LE(e.max_y, 0.65);
    // Obstacle-ahead along a straight path: the corridor meets the wall at d.
    EXPECT_NEAR(DistanceAlongArc(mapper.Snapshot(), Pose2{}, 0.3, 0, 0.3, 3.0), d, 0.06);
  }
}

TEST(StereoObstaclesTest, FloorAndAboveRobotDoNotCount) {
  const HeadAngles head{0, kTilt};
  auto mapper = MakeMapper();
  // Only the floor and a shelf above the robot's height.
  const auto r =
      Render({Floor(), testing::Shelf(1.3, 1.0, 3.0, 1.0)}, TestCalibration(), TestMount(), head);
  ASSERT_TRUE(mapper.ProcessDisparity(r.disparity_px, head, Pose2{}, FromSeconds(1)).ok());
  EXPECT_GT(mapper.last_point_count(), 1000u);
  EXPECT_EQ(mapper.Snapshot().occupied_count, 0u);
  EXPECT_EQ(DistanceAlongArc(mapper.Snapshot(), Pose2{}, 0.3, 0, 0.3, 3.0), kNoObstacle);
}

TEST(StereoObstaclesTest, SgbmOnARenderedPairFindsTheWall) {
  const HeadAngles head{0, kTilt};
  const double d = 1.5;
  // A room behind the obstacle, as in any real scene (a textureless void feeds SGBM noise).
  const auto r = Render({Floor(), testing::WallX(d, 0.6, 0.9), testing::WallX(3.6, 5.0, 3.0)},
                        TestCalibration(), TestMount(), head);
  auto mapper = MakeMapper();
  ASSERT_TRUE(mapper.Process(r.left, r.right, head, Pose2{}, FromSeconds(1)).ok());
  // SGBM agrees with the ground truth on most textured pixels.
  const cv::Mat& disp = mapper.disparity();
  int valid = 0, good = 0;
  for (int v = 0; v < disp.rows; ++v)
    for (int u = 64; u < disp.cols; ++u) {  // the left 64 columns have no match in the right
      const float gt = r.disparity_px.at<float>(v, u);
      if (gt <= 0) continue;
      ++valid;
      if (std::fabs(disp.at<float>(v, u) - gt) <= 1.0f) ++good;
    }
  const double frac = static_cast<double>(good) / valid;
  std::printf("rendered pair: %.1f %% of pixels within 1 px of the true disparity\n", 100 * frac);
  EXPECT_GT(frac, 0.85);
  const Extent e = Occupied(mapper.Snapshot());
  ASSERT_GT(e.count, 10);
  EXPECT_GE(e.min_x, d - 0.1);
  EXPECT_LE(e.max_x, d + 0.1);
  EXPECT_NEAR(DistanceAlongArc(mapper.Snapshot(), Pose2{}, 0.3, 0, 0.3, 3.0), d, 0.1);
}

TEST(StereoObstaclesTest, PanRegistersPointsThroughTheMeasuredAngle) {
  // A wall along the robot's left side at y = 1.2; the head looks left.
  const HeadAngles head{M_PI / 2, kTilt};
  const auto r =
      Render({Floor(), testing::WallY(1.2, -1.0, 1.0, 0.9)}, TestCalibration(), TestMount(), head);
  auto mapper = MakeMapper();
  ASSERT_TRUE(mapper.ProcessDisparity(r.disparity_px, head, Pose2{}, FromSeconds(1)).ok());
  const Extent e = Occupied(mapper.Snapshot());
  ASSERT_GT(e.count, 10);
  EXPECT_GE(e.min_y, 1.2 - 0.051);
  EXPECT_LE(e.max_y, 1.2 + 0.051);
  EXPECT_NEAR(NearestInSector(mapper.Snapshot(), Pose2{}, 1.0, 2.0, 2.0), 1.2, 0.1);
  // The robot's odometry pose registers the grid in the odometry frame: same view from a robot
  // at (1, 0) facing +y sees the wall at odometry x = 1 - 1.2.
  auto mapper2 = MakeMapper();
  ASSERT_TRUE(
      mapper2.ProcessDisparity(r.disparity_px, head, Pose2{1.0, 0.0, M_PI / 2}, FromSeconds(1))
          .ok());
  const Extent e2 = Occupied(mapper2.Snapshot());
  EXPECT_GE(e2.min_x, 1.0 - 1.2 - 0.051);
  EXPECT_LE(e2.max_x, 1.0 - 1.2 + 0.051);
  // Where the frame looked, for the state machine's look-before-start rule: heading + pan.
  const ObstacleSnapshot s1 = mapper.Snapshot(), s2 = mapper2.Snapshot();
  EXPECT_TRUE(s1.view_known);
  EXPECT_NEAR(s1.view_heading_rad, M_PI / 2, 1e-9);
  EXPECT_NEAR(std::fabs(s2.view_heading_rad), M_PI, 1e-9);
  EXPECT_GT(s1.view_half_angle_rad, 0.3);
  EXPECT_FALSE(MakeMapper().Snapshot().view_known);
}

TEST(StereoObstaclesTest, EvidenceDecaysOutOfViewAndClearsWhenSeenThrough) {
  const HeadAngles ahead{0, kTilt};
  const auto wall =
      Render({Floor(), testing::WallX(1.2, 0.4, 0.9)}, TestCalibration(), TestMount(), ahead);
  const auto empty = Render({Floor()}, TestCalibration(), TestMount(), ahead);
  StereoObstacleParams params;
  {
    // One hit (evidence 1) out of view decays with tau = 4 s below 0.6 after 4 ln(1/0.6) = 2 s.
    auto mapper = StereoObstacleMapper(TestCalibration(), TestMount(), params);
    ASSERT_TRUE(mapper.ProcessDisparity(wall.disparity_px, ahead, Pose2{}, FromSeconds(1)).ok());
    const uint32_t seen = mapper.Snapshot().occupied_count;
    ASSERT_GT(seen, 0u);
    const HeadAngles away{M_PI, kTilt};  // the head looks the other way
    const cv::Mat nothing = cv::Mat::zeros(480, 640, CV_32F);
    ASSERT_TRUE(mapper.ProcessDisparity(nothing, away, Pose2{}, FromSeconds(2)).ok());
    EXPECT_EQ(mapper.Snapshot().occupied_count, seen);  // remembered after 1 s
    ASSERT_TRUE(mapper.ProcessDisparity(nothing, away, Pose2{}, FromSeconds(3.2)).ok());
    EXPECT_EQ(mapper.Snapshot().occupied_count, 0u);  // forgotten after 2.2 s
    // Two hits (evidence 2) last 4 ln(2/0.6) = 4.8 s.
    auto m2 = StereoObstacleMapper(TestCalibration(), TestMount(), params);
    ASSERT_TRUE(m2.ProcessDisparity(wall.disparity_px, ahead, Pose2{}, FromSeconds(1)).ok());
    ASSERT_TRUE(m2.ProcessDisparity(wall.disparity_px, ahead, Pose2{}, FromSeconds(1.0001)).ok());
    ASSERT_TRUE(m2.ProcessDisparity(nothing, away, Pose2{}, FromSeconds(5.5)).ok());
    EXPECT_GT(m2.Snapshot().occupied_count, 0u);
    ASSERT_TRUE(m2.ProcessDisparity(nothing, away, Pose2{}, FromSeconds(6.0)).ok());
    EXPECT_EQ(m2.Snapshot().occupied_count, 0u);
  }
  {
    // Someone walked away: the floor behind where they stood is visible now -> cleared at once.
    auto mapper = StereoObstacleMapper(TestCalibration(), TestMount(), params);
    for (int i = 0; i < 4; ++i) {
      ASSERT_TRUE(
          mapper.ProcessDisparity(wall.disparity_px, ahead, Pose2{}, FromSeconds(1 + 0.1 * i))
              .ok());
    }
    ASSERT_GT(mapper.Snapshot().occupied_count, 0u);
    for (int i = 0; i < 3; ++i) {
      ASSERT_TRUE(
          mapper.ProcessDisparity(empty.disparity_px, ahead, Pose2{}, FromSeconds(2 + 0.1 * i))
              .ok());
    }
    EXPECT_EQ(mapper.Snapshot().occupied_count, 0u);
    EXPECT_EQ(DistanceAlongArc(mapper.Snapshot(), Pose2{}, 0.3, 0, 0.3, 3.0), kNoObstacle);
  }
}

TEST(StereoObstaclesTest, GridRecentresAndKeepsWhatItSaw) {
  const HeadAngles ahead{0, kTilt};
  const auto wall =
      Render({Floor(), testing::WallX(1.5, 0.4, 0.9)}, TestCalibration(), TestMount(), ahead);
  auto mapper = MakeMapper();
  ASSERT_TRUE(mapper.ProcessDisparity(wall.disparity_px, ahead, Pose2{}, FromSeconds(1)).ok());
  const Extent before = Occupied(mapper.Snapshot());
  // Robot drove 1 m forward (odometry); the camera now sees nothing (e.g. a dark frame).
  const cv::Mat nothing = cv::Mat::zeros(480, 640, CV_32F);
  ASSERT_TRUE(mapper.ProcessDisparity(nothing, ahead, Pose2{1.0, 0, 0}, FromSeconds(1.01)).ok());
  const Extent after = Occupied(mapper.Snapshot());
  EXPECT_NEAR(mapper.grid().origin_x_m(), 1.0 - 2.0, 0.051);  // recentred
  EXPECT_EQ(after.count, before.count);
  EXPECT_NEAR(after.min_x, before.min_x, 1e-9);  // same odometry-frame cells
  EXPECT_NEAR(DistanceAlongArc(mapper.Snapshot(), Pose2{1.0, 0, 0}, 0.3, 0, 0.3, 2.0), 0.5, 0.06);
}

TEST(StereoObstaclesTest, BadInputIsRefused) {
  auto mapper = MakeMapper();
  const cv::Mat small(100, 100, CV_8UC1, cv::Scalar(0));
  EXPECT_FALSE(mapper.Process(small, small, HeadAngles{}, Pose2{}, FromSeconds(1)).ok());
  const cv::Mat img(480, 640, CV_8UC1, cv::Scalar(0));
  const cv::Mat other(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  EXPECT_FALSE(mapper.Process(img, other, HeadAngles{}, Pose2{}, FromSeconds(1)).ok());
  EXPECT_FALSE(mapper.ProcessDisparity(img, HeadAngles{}, Pose2{}, FromSeconds(1)).ok());
  StereoObstacleParams p;
  p.disparity.num_disparities_px = 50;
  EXPECT_FALSE(p.Validate().ok());
  EXPECT_TRUE(StereoObstacleParams{}.Validate().ok());
  EXPECT_TRUE(TestCalibration().Validate().ok());
  StereoCalibration c = TestCalibration();
  c.baseline_m = 0;
  EXPECT_FALSE(c.Validate().ok());
}

}  // namespace
}  // namespace omninav::obstacle
