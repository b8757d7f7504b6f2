// The obstacle module on the simulator's stereo renderer (drivers/sim): a box put in front of the
// robot is found at the right distance, from the renderer's ground-truth depth and from SGBM on
// its images, also with the head panned toward a box off to the side.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "drivers/sim/stereo_renderer.h"
#include "drivers/sim/world.h"
#include "nav/obstacle/path_queries.h"
#include "nav/obstacle/stereo_obstacles.h"

namespace omninav::obstacle {
namespace {

// A 6 x 6 m room with one 0.4 x 0.6 x 0.5 m box; textured everywhere so SGBM has something.
std::string RoomWithBox(double bx, double by) {
  char buf[2048];
  std::snprintf(buf, sizeof buf, R"({
    "name": "box-test", "wall_height": 2.5,
    "floor": { "texture": { "procedural": "tiles", "seed": 1, "color": [180, 170, 150] } },
    "ceiling": { "texture": { "procedural": "plain", "color": [235, 235, 235] } },
    "walls": [
      { "from": [-1, -3], "to": [5, -3], "base": { "procedural": "bricks", "seed": 2 } },
      { "from": [5, -3], "to": [5, 3], "base": { "procedural": "noise", "seed": 3 } },
      { "from": [5, 3], "to": [-1, 3], "base": { "procedural": "stripes", "seed": 4 } },
      { "from": [-1, 3], "to": [-1, -3], "base": { "procedural": "noise", "seed": 5 } } ],
    "boxes": [ { "center": [%.3f, %.3f], "size": [0.4, 0.6], "height": 0.5,
                 "texture": { "procedural": "wood", "seed": 7, "color": [150, 105, 65] } } ],
    "lights": { "day": { "gain": 1.0, "tint": [1.0, 1.0, 1.0] } },
    "people": { "count": 0, "radius": 0.22, "height": 1.75, "speed_mps": 0.7, "seed": 3 },
    "start": [0, 0, 0] })",
                bx, by);
  return buf;
}

// The obstacle module's view of the simulator's stereo head (stereo_renderer.h geometry).
StereoCalibration CalibrationOf(const sim::StereoOptions& o) {
  StereoCalibration c;
  c.fx_px = o.intrinsics.fx_px;
  c.fy_px = o.intrinsics.fy_px;
  c.cx_px = o.intrinsics.cx_px;
  c.cy_px = o.intrinsics.cy_px;
  c.width_px = o.intrinsics.width_px;
  c.height_px = o.intrinsics.height_px;
  c.baseline_m = o.baseline_m;
  return c;
}
StereoHeadMount MountOf(const sim::StereoOptions& o) {
  StereoHeadMount m;
  m.pan_axis_x_m = o.mount_forward_m;
  m.tilt_axis_height_m = o.height_m;  // the optical centres stay on the tilt axis
  m.camera_left_m = o.baseline_m / 2;
  return m;
}

cv::Mat DepthToDisparity(const cv::Mat& depth, const StereoCalibration& c) {
  cv::Mat d(depth.size(), CV_32F, cv::Scalar(0));
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      const float z = depth.at<float>(v, u);
      if (z > 0) d.at<float>(v, u) = static_cast<float>(c.fx_px * c.baseline_m / double{z});
    }
  return d;
}

struct Case {
  const char* name;
  double box_x, box_y;  // box centre, world
  double pan_rad;
};

TEST(SimStereoTest, BoxInFrontIsDetectedAtItsDistance) {
  const sim::Pose2D robot{0.5, 0.0, 0.0};
  for (const Case& c : {Case{"ahead", 2.0, 0.0, 0.0}, Case{"ahead_far", 2.3, 0.0, 0.0},
                        Case{"left_panned", 1.6, 0.9, 0.7}}) {
    SCOPED_TRACE(c.name);
    auto world = sim::ParseWorld(RoomWithBox(c.box_x, c.box_y), "box-test.json");
    ASSERT_TRUE(world.ok()) << world.status().ToString();
    sim::StereoRenderer renderer(*world);
    sim::StereoFrame frame;
    ASSERT_TRUE(renderer.Render(robot, c.pan_rad, sim::SceneState{}, frame).ok());
    const StereoCalibration calib = CalibrationOf(renderer.options());
    ASSERT_TRUE(calib.Validate().ok());
    const HeadAngles head{c.pan_rad, renderer.options().tilt_rad};
    const Pose2 odom{robot.x_m, robot.y_m, robot.heading_rad};
    // Box faces in the world: the robot-facing side and the lateral extent.
    const double near_x = c.box_x - 0.2, far_x = c.box_x + 0.2;
    const double lo_y = c.box_y - 0.3, hi_y = c.box_y + 0.3;

    for (const bool use_sgbm : {false, true}) {
      SCOPED_TRACE(use_sgbm ? "sgbm" : "ground-truth depth");
      StereoObstacleParams params;
      params.disparity.num_disparities_px = 64;
      params.point_stride_px = 1;  // the sim's images are small (320 x 240)
      StereoObstacleMapper mapper(calib, MountOf(renderer.options()), params);
      const Status s = use_sgbm
                           ? mapper.Process(frame.left, frame.right, head, odom, FromSeconds(1))
                           : mapper.ProcessDisparity(DepthToDisparity(frame.left_depth_m, calib),
                                                     head, odom, FromSeconds(1));
      ASSERT_TRUE(s.ok()) << s.ToString();
      const ObstacleSnapshot g = mapper.Snapshot();
      ASSERT_GT(g.occupied_count, 5u);
      const double tol = use_sgbm ? 0.12 : 0.06;
      int outside = 0;
      for (int iy = 0; iy < kSnapshotCells; ++iy)
        for (int ix = 0; ix < kSnapshotCells; ++ix) {
          if (!g.occupied(ix, iy)) continue;
          const double x = g.CellCentreX(ix), y = g.CellCentreY(iy);
          if (x < near_x - tol || x > far_x + tol || y < lo_y - tol || y > hi_y + tol) ++outside;
        }
      EXPECT_LE(outside, use_sgbm ? 3 : 0) << "occupied cells away from the box (floor?)";
      if (c.pan_rad == 0) {
        // Obstacle ahead along the straight path: the robot centre reaches the box face at
        // near_x - robot x.
        const double d = DistanceAlongArc(g, odom, 0.3, 0.0, 0.3, 3.0);
        std::printf("%s %s: obstacle ahead at %.3f m (true %.3f m), %u cells\n", c.name,
                    use_sgbm ? "sgbm" : "gt  ", d, near_x - robot.x_m, g.occupied_count);
        EXPECT_NEAR(d, near_x - robot.x_m, tol);
      } else {
        const double b = std::atan2(c.box_y - robot.y_m, near_x - robot.x_m);
        const double r = NearestInSector(g, odom, b - 0.6, b + 0.6, 3.0);
        const double true_r = std::hypot(near_x - robot.x_m, lo_y - robot.y_m);
        std::printf("%s %s: nearest at %.3f m (nearest corner %.3f m)\n", c.name,
                    use_sgbm ? "sgbm" : "gt  ", r, true_r);
        EXPECT_NEAR(r, true_r, 0.1);
        // Without the measured pan the same points would land elsewhere.
        EXPECT_EQ(DistanceAlongArc(g, odom, 0.3, 0.0, 0.3, 3.0), kNoObstacle);
      }
    }
  }
}

}  // namespace
}  // namespace omninav::obstacle
