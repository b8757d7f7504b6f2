// Closed loop: the state machine drives a kinematic unicycle through a route. Odometry has a
// scale error (so only homing can finish the job), the "vision" is an ideal homing sensor
// (home vector toward the true node position, error = distance), the obstacle grid is filled from
// a box's true geometry. Checks the phase sequence, the final errors, and that the box is not hit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "tests/nav/statemachine/harness.h"

namespace omninav::sm {
namespace {

using obstacle::WrapAngle;

struct Box {
  double cx, cy, hx, hy;  // centre and half sizes (axis aligned, world frame)
  bool Contains(double x, double y) const {
    return std::fabs(x - cx) <= hx && std::fabs(y - cy) <= hy;
  }
  // Distance from a point to the box (0 inside).
  double Distance(double x, double y) const {
    const double dx = std::max(0.0, std::fabs(x - cx) - hx);
    const double dy = std::max(0.0, std::fabs(y - cy) - hy);
    return std::hypot(dx, dy);
  }
};

class World {
 public:
  explicit World(double odom_scale) : odom_scale_(odom_scale) {}
  Pose2 truth;
  Pose2 odom;
  std::vector<Box> boxes;
  std::vector<std::pair<uint32_t, Pose2>> nodes;
  double min_clearance_m = 1e9;

  void Move(const WheelCommand& c, double dt) {
    // Exact unicycle integration; odometry sees the same motion with a scale error.
    auto integrate = [&](Pose2& p, double v, double w) {
      if (std::fabs(w) < 1e-9) {
        p.x_m += v * dt * std::cos(p.theta_rad);
        p.y_m += v * dt * std::sin(p.theta_rad);
      } else {
        p.x_m += v / w * (std::sin(p.theta_rad + w * dt) - std::sin(p.theta_rad));
        p.y_m -= v / w * (std::cos(p.theta_rad + w * dt) - std::cos(p.theta_rad));
        p.theta_rad = WrapAngle(p.theta_rad + w * dt);
      }
    };
    integrate(truth, c.v_mps, c.w_radps);
    integrate(odom, c.v_mps * odom_scale_, c.w_radps);
    for (const Box& b : boxes)
      min_clearance_m = std::min(min_clearance_m, b.Distance(truth.x_m, truth.y_m));
  }

  // Ideal homing sensor looking at `node`.
  void See(uint32_t node, VisualInput& v) const {
    v.valid = true;
    v.node = node;
    v.positive_matches = 0;
    for (const auto& [id, pose] : nodes) {
      if (id != node) continue;
      const double dx = pose.x_m - truth.x_m, dy = pose.y_m - truth.y_m;
      const double c = std::cos(truth.theta_rad), s = std::sin(truth.theta_rad);
      const double dist = std::hypot(dx, dy);
      v.positive_matches = dist < 5.0 ? 120 : 10;
      v.match_ratio = 0.6f;
      v.home_vx = static_cast<float>(c * dx + s * dy);
      v.home_vy = static_cast<float>(-s * dx + c * dy);
      v.homing_error = static_cast<float>(dist);
      v.rotation_rad = static_cast<float>(WrapAngle(truth.theta_rad - pose.theta_rad));
      v.rotation_valid = true;
    }
  }

  // Perfect obstacle sensing into a 4 x 4 m grid recentred on the robot (odometry frame; the
  // obstacle scenario runs without odometry error so world and odometry frames coincide).
  void Sense(obstacle::ObstacleSnapshot& g) const {
    g = obstacle::ObstacleSnapshot{};
    g.valid = true;
    g.cell_m = 0.05;
    g.origin_x_m = std::floor(odom.x_m / g.cell_m) * g.cell_m - 2.0;
    g.origin_y_m = std::floor(odom.y_m / g.cell_m) * g.cell_m - 2.0;
    for (int iy = 0; iy < obstacle::kSnapshotCells; ++iy)
      for (int ix = 0; ix < obstacle::kSnapshotCells; ++ix)
        for (const Box& b : boxes)
          if (b.Contains(g.CellCentreX(ix), g.CellCentreY(iy))) {
            g.set(ix, iy, true);
            ++g.occupied_count;
          }
  }

 private:
  double odom_scale_;
};

struct RunResult {
  std::vector<Phase> phases;  // distinct phases in the order visited
  bool reached = false;
  double seconds = 0;
};

RunResult Drive(testing::Harness& h, World& w, uint32_t goal, const Route& route, double max_s) {
  RunResult run;
  h.in.odom.pose = w.odom;
  h.ToReadyLocalized(w.truth.theta_rad);
  Command c;
  c.kind = CommandKind::kGoto;
  c.node = goal;
  h.Send(c);
  Route r = route;
  r.request_id = h.LastId(EffectKind::kPlanRoute);
  h.SendRoute(r);
  const int steps = static_cast<int>(max_s / testing::Harness::kDt);
  for (int i = 0; i < steps; ++i) {
    if (run.phases.empty() || run.phases.back() != h.s.phase) run.phases.push_back(h.s.phase);
    if (h.s.mode != Mode::kNavigating) break;
    w.See(h.s.vision_target_node, h.in.visual);
    w.Sense(h.in.obstacles);
    h.in.odom.pose = w.odom;
    h.Step();
    w.Move(h.out.wheels, testing::Harness::kDt);
    run.seconds += testing::Harness::kDt;
  }
  run.reached = h.s.mode == Mode::kReady && h.s.reason == Reason::kGoalReached;
  return run;
}

RouteLeg Leg(uint32_t node, Pose2 p, bool heading) {
  RouteLeg l;
  l.to_node = node;
  l.target = p;
  l.has_target_heading = heading;
  return l;
}

TEST(ClosedLoopTest, ReachesTheGoalThroughAllPhasesDespiteOdometryError) {
  testing::Harness h;
  // The ideal sensor's error is the distance in metres: ask for 2 cm.
  h.p.homing_done_enter_error = 0.02;
  h.p.homing_done_exit_error = 0.04;
  World w(1.05);  // odometry over-reads distance by 5 %
  w.nodes = {{1, {0, 0, 0}}, {2, {3, 1.5, M_PI / 2}}, {3, {3, 3.5, M_PI}}};
  w.truth = w.odom = Pose2{0.15, -0.1, 0.2};  // near node 1, not on it
  Route r;
  r.found = true;
  r.start_node = 1;
  r.start_pose = w.nodes[0].second;
  r.start_has_heading = true;
  r.num_legs = 2;
  r.legs[0] = Leg(2, w.nodes[1].second, false);
  r.legs[1] = Leg(3, w.nodes[2].second, true);
  const RunResult run = Drive(h, w, 3, r, 120.0);
  ASSERT_TRUE(run.reached) << "mode " << ModeName(h.s.mode) << " phase " << PhaseName(h.s.phase)
                           << " reason " << ReasonName(h.s.reason);
  const std::vector<Phase> expect = {Phase::kPoseStabilization,  Phase::kAlignment,
                                     Phase::kGeneralPositioning, Phase::kPoseStabilization,
                                     Phase::kAlignment,          Phase::kGeneralPositioning,
                                     Phase::kPoseStabilization,  Phase::kNone};
  EXPECT_EQ(run.phases, expect);
  const double pos_err = std::hypot(w.truth.x_m - 3, w.truth.y_m - 3.5);
  const double head_err = std::fabs(WrapAngle(w.truth.theta_rad - M_PI));
  EXPECT_LT(pos_err, h.p.homing_done_enter_error + 0.01);
  EXPECT_LT(head_err, h.p.final_heading_tolerance_rad + 0.005);
  EXPECT_EQ(h.s.current_node, 3u);
  std::printf("closed loop: %.1f s simulated, final error %.1f cm, %.2f deg\n", run.seconds,
              pos_err * 100, head_err * 180 / M_PI);
}

TEST(ClosedLoopTest, GoesRoundABoxWithoutTouchingIt) {
  testing::Harness h;
  h.p.stabilize_at_start = false;
  World w(1.0);
  w.nodes = {{1, {0, 0, 0}}, {2, {4, 0, 0}}};
  w.boxes = {{2.0, 0.05, 0.2, 0.3}};  // 0.4 x 0.6 m, squarely on the straight path
  Route r;
  r.found = true;
  r.start_node = 1;
  r.num_legs = 1;
  r.legs[0] = Leg(2, w.nodes[1].second, true);
  const RunResult run = Drive(h, w, 2, r, 120.0);
  ASSERT_TRUE(run.reached) << "phase " << PhaseName(h.s.phase) << " reason "
                           << ReasonName(h.s.reason);
  EXPECT_NE(std::find(run.phases.begin(), run.phases.end(), Phase::kObstacleAvoidance),
            run.phases.end());
  EXPECT_GT(w.min_clearance_m, h.p.robot_radius_m);  // the robot's disc never touched the box
  EXPECT_LT(std::hypot(w.truth.x_m - 4, w.truth.y_m), 0.06);
  std::printf("box: %.1f s simulated, min clearance centre-to-box %.2f m\n", run.seconds,
              w.min_clearance_m);
}

}  // namespace
}  // namespace omninav::sm
