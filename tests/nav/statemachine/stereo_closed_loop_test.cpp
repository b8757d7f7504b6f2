// End to end without threads: the simulator renders the stereo pair on the pan head, the obstacle
// module turns it into the grid, the state machine drives a unicycle toward a node with a box in
// the way, and the head's pan follows the machine's pan target (rate-limited like a drive). The
// omnidirectional vision is an ideal homing sensor here (vision has its own tests).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "drivers/sim/stereo_renderer.h"
#include "drivers/sim/world.h"
#include "nav/obstacle/stereo_obstacles.h"
#include "tests/nav/statemachine/harness.h"

namespace omninav::sm {
namespace {

using obstacle::WrapAngle;

constexpr char kRoom[] = R"({
  "name": "stereo-closed-loop", "wall_height": 2.5,
  "floor": { "texture": { "procedural": "tiles", "seed": 1, "color": [180, 170, 150] } },
  "ceiling": { "texture": { "procedural": "plain", "color": [235, 235, 235] } },
  "walls": [
    { "from": [-1, -3], "to": [6, -3], "base": { "procedural": "bricks", "seed": 2 } },
    { "from": [6, -3], "to": [6, 3], "base": { "procedural": "noise", "seed": 3 } },
    { "from": [6, 3], "to": [-1, 3], "base": { "procedural": "stripes", "seed": 4 } },
    { "from": [-1, 3], "to": [-1, -3], "base": { "procedural": "noise", "seed": 5 } } ],
  "boxes": [ { "center": [2.2, 0.05], "size": [0.4, 0.6], "height": 0.6,
               "texture": { "procedural": "wood", "seed": 7, "color": [150, 105, 65] } } ],
  "lights": { "day": { "gain": 1.0, "tint": [1.0, 1.0, 1.0] } },
  "people": { "count": 0, "radius": 0.22, "height": 1.75, "speed_mps": 0.7, "seed": 3 },
  "start": [0, 0, 0] })";

double BoxDistance(double x, double y) {
  const double dx = std::max(0.0, std::fabs(x - 2.2) - 0.2);
  const double dy = std::max(0.0, std::fabs(y - 0.05) - 0.3);
  return std::hypot(dx, dy);
}

TEST(StereoClosedLoopTest, SeesTheBoxWithThePanHeadAndGoesRoundIt) {
  auto world = sim::ParseWorld(kRoom, "stereo-closed-loop.json");
  ASSERT_TRUE(world.ok()) << world.status().ToString();
  sim::StereoRenderer renderer(*world);
  const sim::StereoOptions& o = renderer.options();
  obstacle::StereoCalibration calib;
  calib.fx_px = o.intrinsics.fx_px;
  calib.fy_px = o.intrinsics.fy_px;
  calib.cx_px = o.intrinsics.cx_px;
  calib.cy_px = o.intrinsics.cy_px;
  calib.width_px = o.intrinsics.width_px;
  calib.height_px = o.intrinsics.height_px;
  calib.baseline_m = o.baseline_m;
  obstacle::StereoHeadMount mount;
  mount.pan_axis_x_m = o.mount_forward_m;
  mount.tilt_axis_height_m = o.height_m;
  mount.camera_left_m = o.baseline_m / 2;
  obstacle::StereoObstacleParams op;
  op.disparity.num_disparities_px = 64;
  op.point_stride_px = 1;
  obstacle::StereoObstacleMapper mapper(calib, mount, op);

  testing::Harness h;
  h.p.stabilize_at_start = false;
  h.p.homing_done_enter_error = 0.02;
  h.p.homing_done_exit_error = 0.04;
  const Pose2 goal{4.5, 0.0, 0.0};
  Pose2 truth{0, 0, 0};
  double pan = 0;
  h.in.odom.pose = truth;
  h.ToReadyLocalized(0.0);
  Command c;
  c.kind = CommandKind::kGoto;
  c.node = 2;
  h.Send(c);
  Route r;
  r.request_id = h.LastId(EffectKind::kPlanRoute);
  r.found = true;
  r.start_node = 1;
  r.num_legs = 1;
  r.legs[0].to_node = 2;
  r.legs[0].target = goal;
  r.legs[0].has_target_heading = true;
  h.SendRoute(r);

  const double dt = testing::Harness::kDt;
  const double max_pan_rate = 2.0;  // rad/s, the head drive
  double min_clearance = 1e9, max_pan_seen = 0;
  bool avoided = false;
  sim::StereoFrame frame;
  int step = 0;
  for (; step < static_cast<int>(90.0 / dt) && h.s.mode == Mode::kNavigating; ++step) {
    if (step % 5 == 0) {  // stereo at 10 Hz
      ASSERT_TRUE(
          renderer.Render({truth.x_m, truth.y_m, truth.theta_rad}, pan, sim::SceneState{}, frame)
              .ok());
      ASSERT_TRUE(
          mapper.Process(frame.left, frame.right, {pan, o.tilt_rad}, truth, h.now + FromSeconds(dt))
              .ok());
      h.in.obstacles = mapper.Snapshot();
    }
    // Ideal homing sensor on the target node.
    const double dx = goal.x_m - truth.x_m, dy = goal.y_m - truth.y_m;
    const double cth = std::cos(truth.theta_rad), sth = std::sin(truth.theta_rad);
    h.in.visual.node = h.s.vision_target_node;
    h.in.visual.positive_matches = 120;
    h.in.visual.match_ratio = 0.6f;
    h.in.visual.home_vx = static_cast<float>(cth * dx + sth * dy);
    h.in.visual.home_vy = static_cast<float>(-sth * dx + cth * dy);
    h.in.visual.homing_error = static_cast<float>(std::hypot(dx, dy));
    h.in.visual.rotation_rad = static_cast<float>(WrapAngle(truth.theta_rad - goal.theta_rad));
    h.in.visual.rotation_valid = true;
    h.in.odom.pose = truth;
    h.Step();
    if (h.s.phase == Phase::kObstacleAvoidance) avoided = true;
    // Unicycle and head drive.
    const double v = h.out.wheels.v_mps, w = h.out.wheels.w_radps;
    truth.x_m += v * dt * std::cos(truth.theta_rad + 0.5 * w * dt);
    truth.y_m += v * dt * std::sin(truth.theta_rad + 0.5 * w * dt);
    truth.theta_rad = WrapAngle(truth.theta_rad + w * dt);
    pan += std::clamp(h.out.pan_target_rad - pan, -max_pan_rate * dt, max_pan_rate * dt);
    max_pan_seen = std::max(max_pan_seen, std::fabs(pan));
    min_clearance = std::min(min_clearance, BoxDistance(truth.x_m, truth.y_m));
  }
  std::printf(
      "stereo closed loop: %.1f s simulated, box clearance %.2f m (robot radius %.2f), "
      "max |pan| %.2f rad, final error %.1f cm\n",
      step * dt, min_clearance, h.p.robot_radius_m, max_pan_seen,
      100 * std::hypot(truth.x_m - goal.x_m, truth.y_m - goal.y_m));
  EXPECT_EQ(h.s.reason, Reason::kGoalReached)
      << ModeName(h.s.mode) << "/" << PhaseName(h.s.phase) << " " << ReasonName(h.s.reason);
  EXPECT_TRUE(avoided);
  EXPECT_GT(min_clearance, h.p.robot_radius_m);  // never touched the box
  EXPECT_GT(max_pan_seen, 0.2);                  // the head looked into the turns
  EXPECT_LT(std::hypot(truth.x_m - goal.x_m, truth.y_m - goal.y_m), 0.04);
}

}  // namespace
}  // namespace omninav::sm
