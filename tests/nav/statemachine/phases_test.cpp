// Table-driven tests of the NAVIGATING phases: alignment tolerance, leaving general positioning
// (odometry bound, matches), obstacle avoidance and its 6 s bound, pose stabilization's
// hysteresis and final heading, homing failure -> relocalize and replan, stale camera/grid.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>

#include "nav/statemachine/motion_laws.h"
#include "tests/nav/statemachine/harness.h"

namespace omninav::sm {
namespace {

using testing::Harness;

TEST(PhasesTest, AlignmentTurnsTowardTheTargetUntilWithinTolerance) {
  Harness h;
  h.ToAlignment();  // facing +1 rad, target straight along +x
  h.Steps(10);
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_LT(h.out.wheels.w_radps, 0);  // turn right, toward the target
  EXPECT_EQ(h.s.phase, Phase::kAlignment);
  // Just outside the tolerance: still aligning.
  h.in.odom.pose.theta_rad = h.p.align_tolerance_rad * 1.5;
  h.Steps(10);
  EXPECT_EQ(h.s.phase, Phase::kAlignment);
  EXPECT_LT(h.out.wheels.w_radps, 0);
  // Inside: must hold for align_hold_cycles.
  h.in.odom.pose.theta_rad = h.p.align_tolerance_rad * 0.5;
  for (int i = 0; i < h.p.align_hold_cycles - 1; ++i) {
    h.Step();
    EXPECT_EQ(h.s.phase, Phase::kAlignment);
  }
  h.Step();
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
}

TEST(PhasesTest, AlignmentUsesTheStoredDepartureHeading) {
  Harness h;
  h.p.stabilize_at_start = false;
  h.ToPlanning();
  Route r = h.OneLegRoute(Pose2{2, 0, 0});
  r.legs[0].has_departure_heading = true;
  r.legs[0].departure_heading_rad = M_PI / 2;  // e.g. leaving through a door first
  h.SendRoute(r);
  h.Steps(5);
  EXPECT_GT(h.out.wheels.w_radps, 0);
  h.in.odom.pose.theta_rad = M_PI / 2;
  h.Steps(h.p.align_hold_cycles);
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
}

TEST(PhasesTest, AlignmentTimeoutGoesOn) {
  Harness h;
  h.ToAlignment();
  h.Steps(static_cast<int>(h.p.align_timeout_s / Harness::kDt) + 2);
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
  EXPECT_NE(h.LastEvent(Event::kAlignmentTimeout), nullptr);
}

TEST(PhasesTest, GeneralPositioningHeadsToTarget) {
  Harness h;
  h.ToGeneralPositioning();
  h.in.odom.pose = Pose2{0, 0.3, 0};  // target (2, 0) is to the right
  h.Steps(40);
  EXPECT_GT(h.out.wheels.v_mps, 0);
  EXPECT_LT(h.out.wheels.w_radps, 0);
  EXPECT_LE(h.out.wheels.v_mps, h.p.max_speed_mps);
  h.in.odom.pose = Pose2{0, 0, M_PI};  // target behind: turn in place first
  h.Step();
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_NE(h.out.wheels.w_radps, 0);
}

// After the turn toward the target the head pointed toward the turn: the robot does not drive off
// until a stereo frame has looked where it is going, and meanwhile points the head there.
TEST(PhasesTest, GeneralPositioningLooksBeforeItDrivesOff) {
  Harness h;
  h.p.look_sides_rad = 0;    // the look along the arc alone (the sides: the test below)
  h.ToGeneralPositioning();  // facing the target (2, 0), standing
  h.in.obstacles.view_known = true;
  h.in.obstacles.view_half_angle_rad = 0.57;
  h.in.obstacles.view_heading_rad = 1.0;  // the newest frame looked 57 deg to the left
  h.Steps(10);
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_NEAR(h.out.pan_target_rad, 0.0, 0.05);  // look ahead
  h.in.obstacles.view_heading_rad = 0.05;        // a frame that looked there
  h.Steps(10);
  EXPECT_GT(h.out.wheels.v_mps, 0);
  // Once under way the head follows the arc as before; an older view does not stop the robot.
  h.in.obstacles.view_heading_rad = 0.5;
  h.Steps(5);
  EXPECT_GT(h.out.wheels.v_mps, 0);
  // Off: drives at once.
  Harness off;
  off.p.look_before_start_rad = 0;
  off.p.look_sides_rad = 0;
  off.ToGeneralPositioning();
  off.in.obstacles.view_known = true;
  off.in.obstacles.view_heading_rad = 1.0;
  off.Steps(10);
  EXPECT_GT(off.out.wheels.v_mps, 0);
}

// Standing, the robot does not drive off before fresh frames have looked to its right and then
// its left (someone may have come up beside it meanwhile), pointing the head there, then along
// the arc. A turn since a look, or a look older than look_sides_max_age_s, does not count.
TEST(PhasesTest, GeneralPositioningLooksToBothSidesBeforeItDrivesOff) {
  Harness h;
  h.ToGeneralPositioning();  // facing the target (2, 0), standing
  ASSERT_GT(h.p.look_sides_rad, 0);
  h.in.obstacles.view_known = true;
  h.in.obstacles.view_half_angle_rad = 0.78;
  h.in.obstacles.view_heading_rad = 0.0;  // looking ahead
  h.Step();
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_NEAR(h.out.pan_target_rad, -h.p.look_sides_rad, 1e-9);  // right first
  h.in.obstacles.view_heading_rad = -h.p.look_sides_rad;
  h.Step();
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_NEAR(h.out.pan_target_rad, h.p.look_sides_rad, 1e-9);  // then left
  h.in.obstacles.view_heading_rad = h.p.look_sides_rad;
  h.Step();
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_NEAR(h.out.pan_target_rad, 0.0, 0.05);  // then along the arc
  h.in.obstacles.view_heading_rad = 0.0;
  h.Steps(10);
  EXPECT_GT(h.out.wheels.v_mps, 0);

  // In general positioning, standing: a frame looks right, then one looks left (head stays there).
  auto looked_right_then_left = [](Harness& x) {
    x.ToGeneralPositioning();
    x.in.obstacles.view_known = true;
    x.in.obstacles.view_half_angle_rad = 0.78;
    x.in.obstacles.view_heading_rad = -x.p.look_sides_rad;
    x.Step();
    x.in.obstacles.view_heading_rad = x.p.look_sides_rad;
    x.Step();
  };
  // A look that went stale before the start: it looks that way again. (The head stays left,
  // so the look along the arc never comes and the look right ages.)
  Harness late;
  looked_right_then_left(late);
  late.Steps(static_cast<int>(late.p.look_sides_max_age_s / Harness::kDt) + 1);
  EXPECT_EQ(late.out.wheels.v_mps, 0);
  EXPECT_NEAR(late.out.pan_target_rad, -late.p.look_sides_rad, 1e-9);

  // Looks from before this phase began (homing's, say) are no looks after the stop.
  Harness before;
  before.ToGeneralPositioning();
  before.in.obstacles.view_known = true;
  before.in.obstacles.view_half_angle_rad = 0.78;
  before.s.looked_right = before.s.looked_left = before.s.phase_since - FromSeconds(0.02);
  before.s.looked_right_heading_rad = before.s.looked_left_heading_rad =
      before.in.odom.pose.theta_rad;
  before.Step();
  EXPECT_EQ(before.out.wheels.v_mps, 0);
  EXPECT_NEAR(before.out.pan_target_rad, -before.p.look_sides_rad, 1e-9);

  // A turn after the looks: those sides are elsewhere now.
  Harness turned;
  looked_right_then_left(turned);
  turned.in.odom.pose.theta_rad = 0.5;  // (target (2, 0) still ahead enough to drive)
  turned.in.obstacles.view_heading_rad = 0.5;
  turned.Step();
  EXPECT_EQ(turned.out.wheels.v_mps, 0);
  EXPECT_NEAR(turned.out.pan_target_rad, -turned.p.look_sides_rad, 1e-9);
}

TEST(PhasesTest, LeavingGeneralPositioning) {
  struct Case {
    const char* name;
    Pose2 odom;
    uint32_t node;
    int matches;
    float ratio;
    bool switches;
  };
  const double b = Params{}.gp_arrival_bound_m;
  const double far = Params{}.gp_match_switch_max_distance_m;
  const std::vector<Case> cases = {
      {"far_no_matches", {0.2, 0, 0}, 2, 0, 0, false},
      {"odometry_within_bound", {2.0 - 0.9 * b, 0, 0}, 2, 0, 0, true},
      {"odometry_just_outside", {2.0 - 1.2 * b, 0, 0}, 2, 0, 0, false},
      {"matches_enough", {2.0 - 0.9 * far, 0, 0}, 2, 40, 0.5f, true},
      {"matches_39", {2.0 - 0.9 * far, 0, 0}, 2, 39, 0.5f, false},
      {"matches_low_ratio", {2.0 - 0.9 * far, 0, 0}, 2, 60, 0.1f, false},
      {"matches_other_node", {2.0 - 0.9 * far, 0, 0}, 5, 80, 0.5f, false},
      {"matches_but_odometry_far", {2.0 - 1.1 * far, 0, 0}, 2, 80, 0.5f, false},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    Harness h;
    h.ToGeneralPositioning();
    h.in.odom.pose = c.odom;
    h.in.visual.node = c.node;
    h.in.visual.positive_matches = c.matches;
    h.in.visual.match_ratio = c.ratio;
    h.Step();
    EXPECT_EQ(h.s.phase, c.switches ? Phase::kPoseStabilization : Phase::kGeneralPositioning);
    EXPECT_EQ(h.s.vision_target_node, 2u);
  }
}

TEST(PhasesTest, StaleCameraDoesNotCountAsMatches) {
  Harness h;
  h.ToGeneralPositioning();
  h.freeze_visual = true;
  h.Steps(40);  // 0.8 s: the observation is older than camera_timeout_s
  h.in.odom.pose = Pose2{1.5, 0, 0};
  h.SeeNode(2, 100, 0.5);
  h.Steps(20);
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
  EXPECT_GT(h.out.wheels.v_mps, 0);  // general positioning runs on odometry alone
}

TEST(PhasesTest, ObstacleAheadSlowsThenAvoids) {
  Harness h;
  h.ToGeneralPositioning();
  h.Steps(40);
  const double free_v = h.out.wheels.v_mps;
  h.PutWallAhead(1.0);  // inside the slow-down distance, beyond the trigger distance
  h.Step();
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
  EXPECT_LT(h.out.wheels.v_mps, free_v);
  EXPECT_GT(h.out.wheels.v_mps, 0);
  h.ClearGrid();
  h.PutWallAhead(0.6);
  h.Step();
  // It stands and looks first (Params::avoid_wait_s): most of what blocks a taught edge walks on.
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_EQ(h.s.hold, Reason::kObstacleBlocked);
  h.Steps(static_cast<int>(h.p.avoid_wait_s / Harness::kDt) - 2);
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  h.Steps(3);
  EXPECT_EQ(h.s.phase, Phase::kObstacleAvoidance);
  EXPECT_NE(h.s.avoid_side, 0);
}

// Someone standing just beside the corridor, 0.6 m away at 38 deg: the corridor is clear, but
// the near field (Params::near_sector_half_angle_rad) slows the robot; closer than
// near_stop_range_m it stops. With the near field off the robot drives on at full speed.
// Farther round, beside the robot (Params::side_limit_*), someone the grid saw come there (moving
// cells) holds it to the side limit's speed, and beyond side_limit_range_m it drives at full
// speed again; a static thing there (a door jamb, a wall) does not slow it.
// Three occupied cells `range_m` from the robot (at the odometry origin) at `bearing_rad`,
// marked moving (someone the grid saw come there) unless told otherwise.
void PutPerson(Harness& h, double range_m, double bearing_rad, bool moving = true) {
  auto& g = h.in.obstacles;
  g.origin_x_m = -2.0f;
  g.origin_y_m = -2.0f;
  const int cx = static_cast<int>((range_m * std::cos(bearing_rad) - g.origin_x_m) / g.cell_m);
  const int cy = static_cast<int>((range_m * std::sin(bearing_rad) - g.origin_y_m) / g.cell_m);
  for (const auto& [ix, iy] : {std::pair{cx, cy}, {cx + 1, cy}, {cx, cy + 1}}) {
    g.set(ix, iy, true);
    g.set_moving(ix, iy, moving);
  }
  g.occupied_count = 3;
}

TEST(PhasesTest, SomeoneJustBesideTheCorridorSlowsTheRobot) {
  Harness off;
  off.p.near_sector_half_angle_rad = 0;
  off.p.side_limit_speed_mps = 0;
  off.ToGeneralPositioning();
  off.Steps(40);
  PutPerson(off, 0.6, 0.66);
  off.Steps(5);
  const double free_v = off.out.wheels.v_mps;
  ASSERT_GT(free_v, 0.2);

  Harness h;
  h.p.side_limit_speed_mps = 0.2;
  h.p.side_limit_hold_s = 0;  // the hold after they leave the grid has its own test (below)
  h.ToGeneralPositioning();
  h.Steps(40);
  EXPECT_NEAR(h.out.wheels.v_mps, free_v, 1e-9);  // nothing there: the same speed
  PutPerson(h, 0.6, 0.66);
  h.Steps(5);
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
  EXPECT_GT(h.out.wheels.v_mps, 0);
  EXPECT_LT(h.out.wheels.v_mps, 0.7 * free_v);
  h.ClearGrid();
  // Closer than near_stop_range_m: stopped. (Within +-40 deg that is inside the corridor too, so on
  // this straight path the corridor's law would stop it as well; see Params.)
  PutPerson(h, 0.42, 0.66);
  h.Steps(5);
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_EQ(h.s.hold, Reason::kObstacleBlocked);
  h.ClearGrid();
  ASSERT_LT(h.p.side_limit_speed_mps, free_v - 0.05);
  PutPerson(h, 0.6, 1.1);  // beside the robot, outside the sector: the side's speed limit
  h.Steps(40);
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
  EXPECT_NEAR(h.out.wheels.v_mps, h.p.side_limit_speed_mps, 1e-9);
  h.ClearGrid();
  PutPerson(h, 0.6, 1.1, /*moving=*/false);  // a jamb there, occupied from the first look
  h.Steps(40);
  EXPECT_NEAR(h.out.wheels.v_mps, free_v, 0.02);
  h.ClearGrid();
  PutPerson(h, 1.0, 1.1);  // farther than side_limit_range_m: full speed again
  h.Steps(40);
  EXPECT_NEAR(h.out.wheels.v_mps, free_v, 0.02);
}

// Someone moving who was within side_limit_range_m anywhere round the robot, here behind its
// side where the limit's sector does not reach, holds the side limit on for side_limit_hold_s
// after the grid has forgotten them (Params::side_limit_hold_s): they may be beside it still,
// unseen. Then the robot drives at full speed again; with no hold, at once.
TEST(PhasesTest, SomeoneSeenBesideTheRobotHoldsTheSideLimitAfterTheGridForgetsThem) {
  Harness h;
  h.p.side_limit_speed_mps = 0.2;
  h.p.side_limit_hold_s = 3.0;
  h.ToGeneralPositioning();
  h.Steps(40);
  const double free_v = h.out.wheels.v_mps;
  ASSERT_GT(free_v, h.p.side_limit_speed_mps + 0.05);
  ASSERT_GT(2.2, h.p.side_limit_half_angle_rad);
  PutPerson(h, 0.6, 2.2);
  h.Steps(5);
  EXPECT_NEAR(h.out.wheels.v_mps, h.p.side_limit_speed_mps, 1e-9);
  h.ClearGrid();
  h.Steps(static_cast<int>((h.p.side_limit_hold_s - 0.3) / Harness::kDt));
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
  EXPECT_NEAR(h.out.wheels.v_mps, h.p.side_limit_speed_mps, 1e-9);
  EXPECT_TRUE(h.out.side_limited);
  h.Steps(static_cast<int>(1.0 / Harness::kDt));
  EXPECT_GT(h.out.wheels.v_mps, h.p.side_limit_speed_mps + 0.05);
  EXPECT_FALSE(h.out.side_limited);

  // Static cells there (a wall behind the robot's side) do not start the hold.
  h.ClearGrid();
  PutPerson(h, 0.6, 2.2, /*moving=*/false);
  h.Steps(5);
  EXPECT_GT(h.out.wheels.v_mps, h.p.side_limit_speed_mps + 0.05);

  Harness none;
  none.p.side_limit_speed_mps = 0.2;
  none.p.side_limit_hold_s = 0;
  none.ToGeneralPositioning();
  none.Steps(40);
  PutPerson(none, 0.6, 1.1);  // inside the sector: limited while the grid holds them
  none.Steps(5);
  EXPECT_NEAR(none.out.wheels.v_mps, none.p.side_limit_speed_mps, 1e-9);
  none.ClearGrid();
  none.Steps(5);
  EXPECT_GT(none.out.wheels.v_mps, none.p.side_limit_speed_mps + 0.05);
}

// Someone who crosses the edge while the robot waits: it drives on along the edge, no detour.
// Back from going round something, it does not wait again before the next round.
TEST(PhasesTest, WaitsForWhatBlocksTheEdgeToMoveOn) {
  Harness h;
  h.ToGeneralPositioning();
  h.Steps(40);
  h.PutWallAhead(0.6);
  h.Steps(static_cast<int>(0.5 * h.p.avoid_wait_s / Harness::kDt));
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  h.ClearGrid();  // walked on
  h.Steps(50);
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
  EXPECT_GT(h.out.wheels.v_mps, 0);
  EXPECT_EQ(h.s.blocked_wait_s, 0);  // the next blockage gets its own wait

  Harness back;
  back.ToObstacleAvoidance();  // waited, then went round
  back.ClearGrid();
  back.Steps(static_cast<int>(back.p.contour_leave_min_s / Harness::kDt) + 2);
  ASSERT_EQ(back.s.phase, Phase::kGeneralPositioning);
  back.PutWallAhead(0.6);
  back.Step();
  EXPECT_EQ(back.s.phase, Phase::kObstacleAvoidance);
}

// Beside a wall, facing into it, with the target along it: every forward arc meets the wall but
// the straight line to the target is clear. General positioning turns on the spot to face the
// target and drives on, instead of going round the wall (and back, as contour following leaves
// once that line is clear).
TEST(PhasesTest, TurnsOnTheSpotWhenOnlyTheArcToTheTargetIsBlocked) {
  Harness h;
  h.ToGeneralPositioning();  // at (0, 0), node 2 at (2, 0)
  auto& g = h.in.obstacles;
  g.origin_x_m = -2.0f;
  g.origin_y_m = -2.0f;
  const int iy = static_cast<int>((0.34 - g.origin_y_m) / g.cell_m);  // a wall along y = 0.34
  for (int ix = 30; ix < 70; ++ix) g.set(ix, iy, true);
  g.occupied_count = 40;
  h.in.odom.pose.theta_rad = 0.7;  // facing into it
  h.Step();
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_LT(h.out.wheels.w_radps, 0);  // toward the target
  h.Steps(static_cast<int>(2 * h.p.avoid_wait_s / Harness::kDt));
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);  // not going round the wall
  h.in.odom.pose.theta_rad = 0.0;                    // turned to face the target
  h.Steps(30);
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
  EXPECT_GT(h.out.wheels.v_mps, 0);
}

TEST(PhasesTest, ObstacleBeyondTheTargetIsIgnored) {
  Harness h;
  h.ToGeneralPositioning();
  h.in.odom.pose = Pose2{1.5, 0, 0};  // target at 0.5 m, wall at 0.6 m
  h.PutWallAhead(2.1);
  h.Step();
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
}

// A contour that leads away from the edge (a wall beside it, a door into the next room) is given
// up beyond Params::contour_leash_m of the line from where the approach began, and the next round
// goes the other way.
TEST(PhasesTest, ContourFollowingIsKeptOnALeashToTheEdge) {
  Harness h;
  h.ToObstacleAvoidance();  // approach from (0, 0) to the node at (2, 0)
  const int side = h.s.avoid_side;
  h.in.odom.pose = Pose2{0.5, -side * 0.6, 0};  // led off the line, still within the leash
  h.Step();
  EXPECT_EQ(h.s.phase, Phase::kObstacleAvoidance);
  h.in.odom.pose = Pose2{0.5, -side * (h.p.contour_leash_m + 0.05), 0};
  h.Step();
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
  EXPECT_EQ(h.s.last_avoid_side, -side);
  h.in.odom.pose = Pose2{0.5, 0, 0};  // back on the line, blocked again
  h.ClearGrid();
  h.Steps(3);
  h.PutWallAhead(1.1);  // 0.6 m ahead of the robot at x = 0.5
  h.Step();
  EXPECT_EQ(h.s.phase, Phase::kObstacleAvoidance);  // at once: it is the same approach's round
  EXPECT_EQ(h.s.avoid_side, -side);
}

// Given up beyond the leash and still blocked there, the other way round must be allowed to
// start: ending it at once handed over to GENERAL_POSITIONING and back every cycle, and the
// robot stood still until the approach timed out. It is bounded by where it began instead.
TEST(PhasesTest, ARoundThatBeginsBeyondTheLeashIsNotEndedAtOnce) {
  Harness h;
  h.ToObstacleAvoidance();  // approach from (0, 0) to the node at (2, 0)
  const int side = h.s.avoid_side;
  const double off = h.p.contour_leash_m + 0.05;
  h.in.odom.pose = Pose2{0.5, -side * off, 0};
  h.Step();
  ASSERT_EQ(h.s.phase, Phase::kGeneralPositioning);  // given up
  h.ClearGrid();
  h.Steps(3);
  h.PutWallAhead(1.1);  // blocked again, still beyond the leash
  h.Step();
  ASSERT_EQ(h.s.phase, Phase::kObstacleAvoidance);
  EXPECT_EQ(h.s.avoid_side, -side);
  h.Steps(5);
  EXPECT_EQ(h.s.phase, Phase::kObstacleAvoidance);  // going round, not bouncing back
  EXPECT_TRUE(h.out.wheels.v_mps > 0 || h.out.wheels.w_radps != 0);
  // Led farther off than where it began by more than the slack: given up as well.
  h.in.odom.pose = Pose2{0.5, -side * (off + h.p.contour_leash_slack_m + 0.05), 0};
  h.Step();
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
}

// The allowance of a round that begins off the line is never more than the slack beyond the
// leash: measured from each round's own start it grew round by round, and a robot going round a
// walker in a corridor was led through the door beside it (apartment roam, seed 3). Beyond it,
// blocked, general positioning heads back to the line, or stands where that way is blocked too.
TEST(PhasesTest, TheLeashAllowanceDoesNotGrowRoundByRound) {
  Harness h;
  h.ToObstacleAvoidance();  // approach from (0, 0) to the node at (2, 0)
  const int side = h.s.avoid_side;
  const double cap = h.p.contour_leash_m + h.p.contour_leash_slack_m;
  h.in.odom.pose = Pose2{0.5, -side * (h.p.contour_leash_m + 0.05), 0};
  h.Step();
  ASSERT_EQ(h.s.phase, Phase::kGeneralPositioning);  // given up at the leash
  h.ClearGrid();
  h.Steps(3);
  h.PutWallAhead(1.1);
  h.Step();
  ASSERT_EQ(h.s.phase, Phase::kObstacleAvoidance);  // the other way round, from 0.75 m off
  h.in.odom.pose = Pose2{0.5, -side * (cap - 0.02), 0};
  h.Step();
  EXPECT_EQ(h.s.phase, Phase::kObstacleAvoidance);  // within the cap
  const double off = cap + 0.02;
  h.in.odom.pose = Pose2{0.5, -side * off, 0};
  h.Step();
  ASSERT_EQ(h.s.phase, Phase::kGeneralPositioning);  // at the cap, not at 0.75 + 0.15 + ...
  h.ClearGrid();
  h.in.odom.pose.theta_rad = std::atan2(side * off, 1.5);  // facing the target
  h.Steps(3);
  // Blocked again, beyond the cap: a wall across the whole grid, 0.6 m ahead.
  auto wall_at_x = [&](double x) {
    for (int iy = 0; iy < h.in.obstacles.size(); ++iy)
      h.in.obstacles.set(static_cast<int>((x - h.in.obstacles.origin_x_m) / 0.05), iy, true);
    h.in.obstacles.occupied_count = static_cast<uint32_t>(h.in.obstacles.size());
  };
  wall_at_x(1.1);
  h.Step();
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);  // no round that would end at once
  EXPECT_TRUE(h.s.returning_to_leash);
  EXPECT_EQ(h.out.wheels.v_mps, 0.0);  // the line is 60 deg round: turns toward it first
  EXPECT_GT(side * h.out.wheels.w_radps, 0.0) << side;
  h.in.odom.pose.theta_rad = side * M_PI / 2;  // facing the line (the target is still blocked)
  int rounds = 0, driving = 0;
  for (int i = 0; i < 20; ++i) {
    h.Step();
    if (h.s.phase == Phase::kObstacleAvoidance) ++rounds;
    if (h.out.wheels.v_mps > 0) ++driving;
  }
  EXPECT_EQ(rounds, 0);
  EXPECT_GT(driving, 15);  // back toward the line
  EXPECT_TRUE(h.s.returning_to_leash);
  h.in.odom.pose.y_m = -side * (h.p.contour_leash_m - 0.05);  // back within the leash
  h.Step();
  EXPECT_FALSE(h.s.returning_to_leash);

  // Beyond the cap with the way back blocked too (a wall beside it, toward the line): stands.
  h.in.odom.pose = Pose2{0.5, -side * off, side * M_PI / 2};
  h.s.returning_to_leash = true;
  h.ClearGrid();
  wall_at_x(1.1);
  for (int ix = 0; ix < h.in.obstacles.size(); ++ix)
    h.in.obstacles.set(
        ix, static_cast<int>((-side * (off - 0.5) - h.in.obstacles.origin_y_m) / 0.05), true);
  int held = 0;
  for (int i = 0; i < 20; ++i) {
    h.Step();
    if (h.s.phase == Phase::kObstacleAvoidance) ++rounds;
    if (h.s.hold == Reason::kObstacleBlocked && h.out.wheels.v_mps == 0 &&
        h.out.wheels.w_radps == 0)
      ++held;
  }
  EXPECT_EQ(rounds, 0);
  EXPECT_EQ(held, 20);
  h.ClearGrid();  // whoever it was walked on
  h.Steps(3);
  EXPECT_EQ(h.s.hold, Reason::kNone);
}

// A route replanned from the node the robot last stood at, when relocalizing recognised nothing,
// leaves from wherever the robot stands (apartment roam, seed 2, target 157: in the bare bedroom,
// 1.7 m from node 6 through its wall). That first line is no taught edge: no leash on it.
TEST(PhasesTest, AnApproachThatBeginsOffItsEdgeHasNoLeash) {
  Harness h;
  h.p.stabilize_at_start = false;
  h.ToPlanning(2);
  Route r = h.OneLegRoute(Pose2{2, 0, 0});
  r.start_pose = Pose2{2, 1.5, 0};  // the edge runs from (2, 1.5) to (2, 0), 2 m from the robot
  h.SendRoute(r);
  h.Steps(h.p.align_hold_cycles);
  ASSERT_EQ(h.s.phase, Phase::kGeneralPositioning);
  h.PutWallAhead(0.6);
  h.WaitForObstacleAvoidance();
  const int side = h.s.avoid_side;
  for (double off : {0.6, 1.0, 1.5}) {  // along the wall, beyond leash and cap
    h.in.odom.pose = Pose2{0, -side * off, 0};
    h.Step();
    EXPECT_EQ(h.s.phase, Phase::kObstacleAvoidance) << off;
    EXPECT_EQ(h.s.avoid_side, side) << off;
  }
}

TEST(PhasesTest, ContourFollowingIsBoundedInTime) {
  Harness h;
  h.ToObstacleAvoidance();
  const double timeout = h.p.contour_follow_timeout_s;
  h.Steps(static_cast<int>(timeout / Harness::kDt) - 2);
  EXPECT_EQ(h.s.phase, Phase::kObstacleAvoidance);
  h.ClearGrid();  // the obstacle is gone behind us
  h.Steps(3);
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
}

// The obstacle (a person) steps out of the way: the robot heads for the target again at once,
// not after the full bounded follow, which along a corridor wall had led it through the next
// door. Not in the first contour_leave_min_s, so that a gap does not flip the phase each cycle.
TEST(PhasesTest, ContourFollowingEndsWhenTheWayToTheTargetClears) {
  Harness h;
  h.ToObstacleAvoidance();
  h.Steps(static_cast<int>(2.0 / Harness::kDt));
  EXPECT_EQ(h.s.phase, Phase::kObstacleAvoidance);  // still in the way
  h.ClearGrid();
  h.Step();
  EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);

  Harness early;
  early.ToObstacleAvoidance();
  early.ClearGrid();
  early.Steps(static_cast<int>(early.p.contour_leave_min_s / Harness::kDt) - 5);
  EXPECT_EQ(early.s.phase, Phase::kObstacleAvoidance);
  early.Steps(10);
  EXPECT_EQ(early.s.phase, Phase::kGeneralPositioning);

  Harness off;  // switched off: the paper's bounded follow
  off.p.contour_leave_when_clear = false;
  off.ToObstacleAvoidance();
  off.ClearGrid();
  off.Steps(static_cast<int>(2.0 / Harness::kDt));
  EXPECT_EQ(off.s.phase, Phase::kObstacleAvoidance);
}

// Following a contour at the follow distance but heading into it (its nearest point 45 deg off
// the nose on the followed side, outside the follower's front sector): the robot must turn away
// from it, not creep straight on while the grid's sweep scales its speed down to zero (the
// stall of the kill -9 fault run). A contour abeam at the same distance is followed straight on.
TEST(PhasesTest, ContourFollowingTurnsAwayFromAContourItHeadsInto) {
  for (const bool heading_into : {true, false}) {
    Harness h;
    h.ToObstacleAvoidance();
    const int side = h.s.avoid_side;
    ASSERT_NE(side, 0);
    h.ClearGrid();
    auto& g = h.in.obstacles;
    auto mark = [&](double x, double y) {
      const int ix = static_cast<int>(std::floor((x - g.origin_x_m) / g.cell_m));
      const int iy = static_cast<int>(std::floor((y - g.origin_y_m) / g.cell_m));
      if (!g.occupied(ix, iy)) g.set(ix, iy, true), ++g.occupied_count;
    };
    const double c = 0.5 / std::sqrt(2.0);
    for (double t = -0.8; t <= 0.8; t += 0.02) {
      if (heading_into) {
        mark(c + t / std::sqrt(2.0), side * (c - t / std::sqrt(2.0)));  // nearest (c, c): 45 deg
      } else {
        mark(t, side * 0.5);  // abeam, parallel to the heading
      }
    }
    for (int i = 0; i < 40; ++i) {  // 2 s: past the acceleration limits' ramps
      h.Step();
      ASSERT_EQ(h.s.phase, Phase::kObstacleAvoidance);
      if (i < 30) continue;
      if (heading_into) {
        // Turning away from the contour, either on an arc whose sweep is free for the slow-down
        // distance at a useful speed, or on the spot (before: v 0.003 m/s, w 0.009 rad/s,
        // the sweep meeting the contour 0.41 m ahead and scaling the speed to nothing).
        const double v = h.out.wheels.v_mps, w = h.out.wheels.w_radps;
        EXPECT_LT(side * w, 0) << "cycle " << i;
        const bool arc_away = v >= 0.03 && obstacle::DistanceAlongArc(
                                               g, h.in.odom.pose, v, w, h.p.corridor_half_width_m(),
                                               h.p.contour.front_slow_m) == obstacle::kNoObstacle;
        const bool spot_turn = v == 0 && std::fabs(w) >= 0.3;
        EXPECT_TRUE(arc_away || spot_turn) << "cycle " << i << " v " << v << " w " << w;
      } else {
        EXPECT_GT(h.out.wheels.v_mps, 0.1) << "cycle " << i;
        EXPECT_LT(std::fabs(h.out.wheels.w_radps), 0.2) << "cycle " << i;
      }
    }
  }
}

// Cycling between general positioning and contour following without getting nearer the target
// (a corner) is a homing failure after gp_no_progress_timeout_s, though each hand-over between
// the two phases starts a new phase: the approach's watchdog runs on across them.
TEST(PhasesTest, CyclingWithoutProgressIsAHomingFailure) {
  Harness h;
  h.ToObstacleAvoidance();  // the harness's robot does not move: no progress
  // The watchdog runs from the approach's start, through the wait before going round.
  const int n =
      static_cast<int>((h.p.gp_no_progress_timeout_s - h.s.approach_stalled_s) / Harness::kDt);
  bool cycled = false;
  for (int i = 0; i < n - 10; ++i) {
    h.Step();
    ASSERT_EQ(h.s.mode, Mode::kNavigating);
    if (h.s.phase == Phase::kGeneralPositioning) cycled = true;
  }
  EXPECT_TRUE(cycled);  // it did go back to general positioning in between
  h.Steps(20);
  EXPECT_EQ(h.s.reason, Reason::kHomingFailed) << ModeName(h.s.mode) << "/" << PhaseName(h.s.phase);
  EXPECT_NE(h.LastEvent(Event::kHomingFailed), nullptr);
}

TEST(PhasesTest, AvoidanceTimerStopsWhileTheGridIsStale) {
  Harness h;
  h.ToObstacleAvoidance();
  h.freeze_grid = true;
  h.Steps(static_cast<int>(2 * h.p.contour_follow_timeout_s / Harness::kDt));
  EXPECT_EQ(h.s.phase, Phase::kObstacleAvoidance);
  EXPECT_EQ(h.s.hold, Reason::kObstacleGridStale);
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_EQ(h.out.wheels.w_radps, 0);
}

TEST(PhasesTest, GeneralPositioningWithStaleGridHolds) {
  Harness h;
  h.ToGeneralPositioning();
  h.freeze_grid = true;
  h.Steps(40);
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_EQ(h.s.hold, Reason::kObstacleGridStale);
  h.freeze_grid = false;
  h.Steps(20);
  EXPECT_GT(h.out.wheels.v_mps, 0);
}

TEST(PhasesTest, PoseStabilizationAppliesEq4) {
  Harness h;
  h.ToPoseStabilization();
  h.SeeNode(2, 80, std::hypot(0.2, 0.2), 0.2, 0.2);  // home vector 45 deg to the left
  h.Steps(50);
  EXPECT_GT(h.out.wheels.v_mps, 0);
  EXPECT_GT(h.out.wheels.w_radps, 0);
  const double a = M_PI / 4;
  EXPECT_NEAR(h.out.wheels.w_radps, h.p.eq4_K_alpha_per_s * a, 1e-6);
  EXPECT_NEAR(h.out.wheels.v_mps,
              std::exp(h.p.eq4_k_alpha * a * a) * std::hypot(0.2, 0.2) * h.p.homing_speed_gain,
              1e-6);
  h.SeeNode(2, 80, 0.5, -0.2, 0.0);  // home is straight behind: turn, barely move
  h.Step();
  EXPECT_LT(h.out.wheels.v_mps, 1e-3);
}

// The homing error sequence decides: each case lists errors (one per cycle) and whether the
// leg ends (final alignment starts) by the end.
TEST(PhasesTest, HomingHysteresis) {
  const Params p;
  const double in = p.homing_done_enter_error * 0.5;
  const double band = 0.5 * (p.homing_done_enter_error + p.homing_done_exit_error);
  const double out = p.homing_done_exit_error * 1.5;
  const int n = p.homing_done_hold_cycles;
  struct Case {
    const char* name;
    std::vector<double> errors;
    bool done;
  };
  auto repeat = [](std::vector<double> v, double e, int k) {
    for (int i = 0; i < k; ++i) v.push_back(e);
    return v;
  };
  const std::vector<Case> cases = {
      {"below_for_n", repeat({}, in, n), true},
      {"below_for_n_minus_1", repeat({}, in, n - 1), false},
      {"band_only_never_settles", repeat({}, band, 3 * n), false},
      {"noise_in_band_keeps_settled", repeat(repeat({in}, band, n), band, 0), true},
      {"exit_resets", repeat(repeat(repeat({}, in, n - 1), out, 1), in, n - 1), false},
      {"exit_then_recover", repeat(repeat(repeat({}, in, n - 1), out, 1), in, n), true},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    Harness h;
    h.ToPoseStabilization();
    bool moved_while_settled = false;
    for (double e : c.errors) {
      h.SeeNode(2, 80, e, 0.1, 0.0);
      h.Step();
      if (h.s.settled && h.out.wheels.v_mps != 0) moved_while_settled = true;
    }
    EXPECT_EQ(h.s.final_align, c.done);
    EXPECT_FALSE(moved_while_settled);  // settled means wheels held: no start-stop dither
  }
}

// With a refine threshold, a goal's homing settles at once below it, and below the enter threshold
// only after homing on (and moving) for refine_s, so an error that stays between the two costs
// that long and no more. Time spent between them counts once over the phase.
TEST(PhasesTest, HomingRefinesBelowTheEnterThresholdForABoundedTime) {
  Harness h;
  h.p.homing_done_refine_error = 0.4 * h.p.homing_done_enter_error;
  h.p.homing_done_refine_s = 1.0;
  h.ToPoseStabilization();
  const double between = 0.7 * h.p.homing_done_enter_error;
  const int refine_cycles = static_cast<int>(h.p.homing_done_refine_s / Harness::kDt);
  for (int i = 0; i < refine_cycles - 2; ++i) {
    h.SeeNode(2, 80, between, between, 0.0);
    h.Step();
    ASSERT_FALSE(h.s.settled) << i;
    EXPECT_GT(h.out.wheels.v_mps, 0);  // homing on toward the node
  }
  h.SeeNode(2, 80, 0.5 * h.p.homing_done_exit_error + 0.5 * h.p.homing_done_enter_error, 0.01, 0);
  h.Step();  // in the hysteresis band: neither settles nor spends refinement time
  h.SeeNode(2, 80, between, between, 0.0);
  h.Steps(5);
  EXPECT_TRUE(h.s.settled);
  h.Steps(h.p.homing_done_hold_cycles);
  EXPECT_TRUE(h.s.final_align);

  Harness at_once;
  at_once.p = h.p;
  at_once.ToPoseStabilization();
  at_once.SeeNode(2, 80, 0.5 * at_once.p.homing_done_refine_error, 0.001, 0.0);
  at_once.Step();
  EXPECT_TRUE(at_once.s.settled);
}

// Settling is decided on the mean of the last frames' errors: one low frame among frames above
// the enter threshold does not settle the robot (the roam's 6.9 cm short arrival), and homing
// drives on through it; frames that are low on average do settle it.
TEST(PhasesTest, HomingSettlesOnTheMeanErrorOfTheLastFrames) {
  Harness h;
  h.p.homing_done_average_frames = 3;
  h.p.homing_done_refine_error = 0.4 * h.p.homing_done_enter_error;
  h.ToPoseStabilization();
  const double above = 1.4 * h.p.homing_done_enter_error;
  const double low = 0.1 * h.p.homing_done_refine_error;
  for (int i = 0; i < 5; ++i) {
    h.SeeNode(2, 80, above, above, 0.0);
    h.Step();
  }
  h.SeeNode(2, 80, low, low, 0.0);  // one frame below the refine threshold
  h.Step();
  EXPECT_FALSE(h.s.settled);
  EXPECT_GT(h.out.wheels.v_mps, 0);
  h.SeeNode(2, 80, above, above, 0.0);
  h.Step();
  EXPECT_FALSE(h.s.settled);
  h.SeeNode(2, 80, low, low, 0.0);
  h.Steps(2);
  EXPECT_FALSE(h.s.settled);  // the mean of (above, low, low) is still above refine
  h.Step();
  EXPECT_TRUE(h.s.settled);  // three low frames
  h.Steps(h.p.homing_done_hold_cycles);
  EXPECT_TRUE(h.s.final_align);

  // Entering the phase starts the average again: the first frames alone do not settle it.
  Harness f;
  f.p = h.p;
  f.ToPoseStabilization();
  f.SeeNode(2, 80, low, low, 0.0);
  f.Steps(f.p.homing_done_average_frames - 1);
  EXPECT_FALSE(f.s.settled);
  f.Step();
  EXPECT_TRUE(f.s.settled);
}

// At a node seen through few features the home vector's direction is noise: each frame points
// elsewhere with a norm of ~2.5x the enter threshold, while the robot stands on the node and Eq. 4
// turns it to and fro. The mean of the frames' vectors (in the odometry frame, so the turning
// does not matter) is small, and the robot settles; the mean of their norms never is (the
// apartment's node 14, Params::homing_done_average_vectors, off by default).
TEST(PhasesTest, NoisyHomeVectorsAtTheNodeSettleOnTheirMean) {
  for (const bool vectors : {true, false}) {
    SCOPED_TRACE(vectors ? "mean vector" : "mean of norms");
    Harness h;
    h.p.homing_done_average_frames = 6;
    h.p.homing_done_average_vectors = vectors;
    h.ToPoseStabilization();
    const double e = 2.5 * h.p.homing_done_enter_error;
    bool settled = false;
    for (int frame = 0; frame < 60 && !settled; ++frame) {
      // Each frame (one per step here) points the golden angle on from the last in the odometry
      // frame, and the robot has turned in place since.
      const double world_dir = frame * 2.39996;
      const double robot_dir = world_dir - h.in.odom.pose.theta_rad;
      h.SeeNode(2, 80, e, std::cos(robot_dir), std::sin(robot_dir));
      h.Step();
      settled = h.s.settled;
      h.in.odom.pose.theta_rad += 0.2;
    }
    EXPECT_EQ(settled, vectors);
  }
}

// Near the goal Eq. 4 crawls; homing_min_speed_mps raises the forward speed to a floor, scaled
// like Eq. 4 by the vector's direction, so a vector to the side still turns the robot first.
TEST(PhasesTest, HomingSpeedFloorNearTheGoal) {
  Harness h;
  h.p.homing_min_speed_mps = 0.1;
  h.ToPoseStabilization();
  const double e = 1.5 * h.p.homing_done_exit_error;  // not settled
  h.SeeNode(2, 80, e, e, 0.0);                        // ahead
  h.Steps(50);                                        // past the acceleration limit
  const double eq4 = h.p.homing_speed_gain * e;
  ASSERT_LT(eq4, h.p.homing_min_speed_mps);
  EXPECT_NEAR(h.out.wheels.v_mps, h.p.homing_min_speed_mps, 1e-3);
  h.SeeNode(2, 80, e, 0.0, e);  // to the left: turn, barely drive
  h.Steps(3);
  EXPECT_GT(h.out.wheels.w_radps, 0);
  EXPECT_LT(h.out.wheels.v_mps,
            h.p.homing_min_speed_mps * std::exp(h.p.eq4_k_alpha * M_PI * M_PI / 4) + 1e-6);
  // Far from the goal Eq. 4 is faster than the floor and is left alone.
  const double far = 1.75 * h.p.homing_min_speed_mps / h.p.homing_speed_gain;
  ASSERT_LT(h.p.homing_speed_gain * far, h.p.homing_max_speed_mps);
  h.SeeNode(2, 80, far, far, 0.0);
  h.Steps(50);
  EXPECT_NEAR(h.out.wheels.v_mps, h.p.homing_speed_gain * far, 1e-3);
  // No vector: no speed, floor or not.
  EXPECT_EQ(Eq4Command(0, 0, h.p.eq4_k_alpha, 1.0, 0.5, 0.02, 0.2, 1.0).v_mps, 0);
  // Floor off: the paper's law, |u| speed_gain straight ahead.
  EXPECT_DOUBLE_EQ(Eq4Command(0.01, 0, h.p.eq4_k_alpha, 1.0, 0.5, 0.0, 0.2, 1.0).v_mps, 0.005);
}

// One camera frame under the threshold, held for many control cycles, does not end homing: the
// hold counts frames too. Three frames do.
TEST(PhasesTest, HomingDoneNeedsSeveralCameraFrames) {
  Harness h;
  h.ToPoseStabilization();
  h.freeze_visual = true;  // the vision thread's last frame, stamp unchanged
  auto new_frame = [&h] { h.in.visual.stamp = h.now + FromSeconds(Harness::kDt); };
  auto done = [&h] { return h.s.final_align || h.s.reason == Reason::kGoalReached; };
  new_frame();
  h.SeeNode(2, 80, 0.5 * h.p.homing_done_enter_error, 0.1, 0.0);
  h.Steps(2 * h.p.homing_done_hold_cycles);  // 0.4 s: still fresh (camera_timeout_s)
  EXPECT_TRUE(h.s.settled);
  EXPECT_FALSE(done());
  EXPECT_EQ(h.s.phase, Phase::kPoseStabilization);
  for (int f = 1; f < h.p.homing_done_hold_frames; ++f) {  // new frames, each also under it
    EXPECT_FALSE(done());
    new_frame();
    h.Steps(h.p.homing_done_hold_cycles);
  }
  EXPECT_TRUE(done());
}

// Homing that settles where trusted odometry says the node is not (a false equilibrium of the
// image error, 1.4 m short here) is no arrival: the robot approaches on odometry alone (the
// visual switch stays off) and homes again from within gp_arrival_bound_m; settling off the
// node a second time is a homing failure. Without trusted odometry homing is believed.
TEST(PhasesTest, HomingSettledWhereOdometryDisagreesIsNotArrival) {
  auto settle = [](Harness& h) {  // converged image error over enough cycles and frames
    h.SeeNode(2, 80, 0.0);
    h.Steps(h.p.homing_done_hold_cycles + h.p.homing_done_hold_frames);
  };
  auto to_homing_far = [](Harness& h) {  // visual switch 1.4 m before node 2 at (2, 0)
    h.ToGeneralPositioning();
    h.in.odom.pose = Pose2{0.6, 0.0, 0.0};
    h.SeeNode(2, 80, 0.5, 0.1, 0.0);
    h.Step();
    ASSERT_EQ(h.s.phase, Phase::kPoseStabilization);
  };
  {
    SCOPED_TRACE("approached again, then reached");
    Harness h;
    to_homing_far(h);
    settle(h);
    EXPECT_NE(h.LastEvent(Event::kHomingDisagreesWithOdometry), nullptr);
    EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
    EXPECT_FALSE(h.s.final_align);
    h.SeeNode(2, 80, 0.5, 0.1, 0.0);  // many matches, 1.4 m away: no visual switch now
    h.Steps(5);
    EXPECT_EQ(h.s.phase, Phase::kGeneralPositioning);
    EXPECT_GT(h.out.wheels.v_mps, 0);        // driving on toward the node
    h.in.odom.pose = Pose2{1.85, 0.0, 0.0};  // within the arrival bound
    h.Step();
    ASSERT_EQ(h.s.phase, Phase::kPoseStabilization);
    settle(h);
    EXPECT_TRUE(h.s.final_align);  // believed this time: final heading alignment
    EXPECT_EQ(h.LastEvent(Event::kHomingFailed), nullptr);
  }
  {
    SCOPED_TRACE("off the node twice: homing failure");
    Harness h;
    to_homing_far(h);
    settle(h);
    ASSERT_EQ(h.s.phase, Phase::kGeneralPositioning);
    h.in.odom.pose = Pose2{1.85, 0.0, 0.0};
    h.Step();
    ASSERT_EQ(h.s.phase, Phase::kPoseStabilization);
    h.in.odom.pose = Pose2{0.6, 0.0, 0.0};  // homing led it away again
    h.ClearEffects();
    settle(h);
    EXPECT_NE(h.LastEvent(Event::kHomingFailed), nullptr);
    EXPECT_EQ(h.s.reason, Reason::kHomingFailed);
    EXPECT_NE(h.s.mode, Mode::kReady);
  }
  {
    SCOPED_TRACE("odometry not trusted: homing is believed");
    Harness h;
    h.p.odometry_trust_distance_m = 0;
    to_homing_far(h);
    settle(h);
    EXPECT_EQ(h.LastEvent(Event::kHomingDisagreesWithOdometry), nullptr);
    EXPECT_TRUE(h.s.final_align);
  }
}

TEST(PhasesTest, FinalHeadingAlignmentThenGoalReached) {
  Harness h;
  h.ToFinalAlignment();
  h.in.visual.rotation_rad = 0.3f;  // robot is 0.3 rad left of the stored heading
  h.Steps(20);
  EXPECT_LT(h.out.wheels.w_radps, 0);
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  h.in.visual.rotation_rad = 0.01f;
  h.Steps(h.p.final_align_hold_cycles);
  EXPECT_EQ(h.s.mode, Mode::kReady);
  EXPECT_EQ(h.s.reason, Reason::kGoalReached);
  EXPECT_EQ(h.s.current_node, 2u);
  EXPECT_NE(h.LastEvent(Event::kGoalReached), nullptr);
  // Arrival pins the map pose to the node: odometry drift is absorbed. The heading is the
  // measured one: 0.01 rad left of the stored heading (inside the tolerance).
  const Pose2 m = MapPose(h.s, h.in.odom.pose);
  EXPECT_NEAR(m.x_m, 2.0, 1e-9);
  EXPECT_NEAR(m.y_m, 0.0, 1e-9);
  EXPECT_NEAR(m.theta_rad, 0.01, 1e-6);
}

// A view whose rotation disagrees with the map heading by more than a pin may correct (a
// corridor's symmetric features) does not turn the robot away from it: the map heading decides.
TEST(PhasesTest, FinalAlignmentDoesNotFollowAViewFarFromTheMapHeading) {
  Harness h;
  h.ToFinalAlignment();
  h.in.visual.rotation_rad = static_cast<float>(2.0 * h.p.pin_heading_max_correction_rad);
  h.Steps(h.p.final_align_hold_cycles + 1);
  EXPECT_EQ(h.s.reason, Reason::kGoalReached);  // on the stored heading by the map: done
  EXPECT_NEAR(MapPose(h.s, h.in.odom.pose).theta_rad, 0.0, 1e-6);
}

// A node passed through (no stored heading to align to) still measures the heading: the pin
// takes the panoramas' rotation, not the odometry heading, which carries whatever error the
// last localization or pin left in it.
TEST(PhasesTest, PassingANodePinsTheHeadingHomingMeasured) {
  Harness h;
  h.ToGeneralPositioningOnTwoLegs();
  h.in.odom.pose = Pose2{2.0, 0.0, 0.3};  // odometry: 0.3 rad left of the node's heading
  h.SeeNode(2, 80, 0.0);
  h.in.visual.rotation_valid = true;
  h.in.visual.rotation_rad = -0.05f;  // the camera: 0.05 rad right of it
  h.Steps(1 + h.p.homing_done_hold_cycles);
  ASSERT_EQ(h.s.leg_index, 1);
  Pose2 m = MapPose(h.s, h.in.odom.pose);
  EXPECT_NEAR(m.x_m, 2.0, 1e-9);
  EXPECT_NEAR(m.theta_rad, -0.05, 1e-6);
  // A view that disagrees with the map heading by more than pin_heading_max_correction_rad is
  // the likelier one to be wrong: the map heading is kept.
  Harness f;
  f.ToGeneralPositioningOnTwoLegs();
  f.in.odom.pose = Pose2{2.0, 0.0, 0.3};
  f.SeeNode(2, 80, 0.0);
  f.in.visual.rotation_valid = true;
  f.in.visual.rotation_rad = static_cast<float>(0.3 - 1.5 * f.p.pin_heading_max_correction_rad);
  f.Steps(1 + f.p.homing_done_hold_cycles);
  ASSERT_EQ(f.s.leg_index, 1);
  EXPECT_NEAR(MapPose(f.s, f.in.odom.pose).theta_rad, 0.3, 1e-6);
  // Without a rotation estimate the odometry heading is kept.
  Harness g;
  g.ToGeneralPositioningOnTwoLegs();
  g.in.odom.pose = Pose2{2.0, 0.0, 0.3};
  g.SeeNode(2, 80, 0.0);
  g.Steps(1 + g.p.homing_done_hold_cycles);
  ASSERT_EQ(g.s.leg_index, 1);
  m = MapPose(g.s, g.in.odom.pose);
  EXPECT_NEAR(m.theta_rad, 0.3, 1e-6);
}

TEST(PhasesTest, TwoLegsRunInSequence) {
  Harness h;
  h.ToGeneralPositioningOnTwoLegs();
  h.in.odom.pose = Pose2{2.0, 0.0, 0.0};
  h.SeeNode(2, 80, 0.0);
  h.Steps(1 + h.p.homing_done_hold_cycles);
  EXPECT_EQ(h.s.leg_index, 1);  // no stored heading on leg 0: no final alignment
  EXPECT_EQ(h.s.phase, Phase::kAlignment);
  EXPECT_EQ(h.s.vision_target_node, 3u);
  h.Steps(5);
  EXPECT_GT(h.out.wheels.w_radps, 0);  // node 3 is to the left
}

TEST(PhasesTest, HomingFailureRelocalizesAndReplans) {
  Harness h;
  h.ToPoseStabilization();
  h.ClearEffects();
  h.SeeNode(2, 5, 0.5, 0.1, 0.0);  // too few matches: the place changed
  const int n = static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt);
  h.Steps(n - 5);
  EXPECT_EQ(h.s.phase, Phase::kPoseStabilization);
  EXPECT_EQ(h.s.hold, Reason::kTooFewMatches);
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  h.Steps(10);
  EXPECT_EQ(h.s.mode, Mode::kLocalizing);
  EXPECT_EQ(h.s.reason, Reason::kHomingFailed);
  ASSERT_NE(h.LastEvent(Event::kHomingFailed), nullptr);
  const Effect* loc = h.Last(EffectKind::kLocalize);
  ASSERT_NE(loc, nullptr);
  EXPECT_TRUE(h.s.has_goal);
  h.in.localization.request_id = loc->request_id;
  h.in.localization.accepted = true;
  h.in.localization.node = 4;
  h.in.localization.node_pose = Pose2{1.5, 0.5, 0};
  h.Step();
  EXPECT_EQ(h.s.mode, Mode::kNavigating);
  EXPECT_EQ(h.s.phase, Phase::kPlanning);
  const Effect* plan = h.Last(EffectKind::kPlanRoute);
  ASSERT_NE(plan, nullptr);
  EXPECT_EQ(plan->node, 4u);        // from where we really are
  EXPECT_EQ(plan->other_node, 2u);  // to the same goal
}

TEST(PhasesTest, RelocalizationAttemptsAreBounded) {
  Harness h;
  h.p.relocalize_max_attempts = 1;
  h.p.odometry_trust_distance_m = 0;   // no driving on by odometry: every failure relocalizes
  h.p.lost_recovery_max_attempts = 0;  // bounded too: LostTest
  h.ToPoseStabilization();
  h.p.stabilize_at_start = true;
  for (int attempt = 0; attempt < 2; ++attempt) {
    h.SeeNode(2, 0, 0.5);
    h.Steps(static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt) + 5);
    if (attempt == 1) break;
    ASSERT_EQ(h.s.mode, Mode::kLocalizing);
    h.in.localization.request_id = h.LastId(EffectKind::kLocalize);
    h.in.localization.accepted = true;
    h.in.localization.node = 1;
    h.Step();
    h.SendRoute(h.OneLegRoute(Pose2{2, 0, 0}));
    ASSERT_EQ(h.s.phase, Phase::kPoseStabilization);  // on the start node first
  }
  EXPECT_EQ(h.s.mode, Mode::kReady);
  EXPECT_EQ(h.s.reason, Reason::kRelocalizeExhausted);
}

TEST(PhasesTest, AWeakViewSteersButDoesNotCertifyArrival) {
  Harness h;
  h.p.homing_min_matches = 12;
  h.ToPoseStabilization();
  h.in.visual.node_reference_matches = 53;  // what the node's own place gave at teaching
  h.SeeNode(2, 14, 0.0);                    // the image error's minimum, on a weak view
  h.Steps(h.p.homing_done_hold_cycles * 4);
  EXPECT_FALSE(h.s.settled);
  EXPECT_FALSE(h.s.final_align);
  EXPECT_EQ(h.s.phase, Phase::kPoseStabilization);
  EXPECT_EQ(h.LastEvent(Event::kHomingFailed), nullptr);  // not lost either: 14 >= 12
  h.SeeNode(2, 45, 0.0);
  h.Steps(h.p.homing_done_hold_cycles + 2);
  EXPECT_TRUE(h.s.final_align);
}

TEST(PhasesTest, ABareNodeIsCertifiedOnWhatItsOwnPlaceGave) {
  Harness h;
  h.p.homing_min_matches = 12;
  h.ToPoseStabilization();
  h.in.visual.node_reference_matches = 13;  // a bare node: 13 matches at its own place
  h.SeeNode(2, 14, 0.0);
  h.Steps(h.p.homing_done_hold_cycles + 2);
  EXPECT_TRUE(h.s.final_align);
}

// The bare bedroom at night: the stop's view has stayed below the homing floor (9 matches)
// with the robot on the node. Homing would fail there; with the view's error small and trusted
// odometry on the node, the stop is reached instead, aligned on the odometry heading, and the
// map pose is not put on the node (the view did not measure it).
TEST(PhasesTest, AStopSeenWeaklyIsReachedWhereOdometryAgrees) {
  Harness h;
  h.p.homing_min_matches = 12;
  h.p.homing_weak_view_min_matches = 6;
  h.p.homing_done_average_frames = 3;
  h.ToPoseStabilization();
  h.in.odom.pose = Pose2{1.93, 0.04, -0.2};  // 8 cm from node 2 by odometry, turned away
  h.SeeNode(2, 9, 0.024);
  const int fail_steps = static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt);
  h.Steps(fail_steps - 5);
  EXPECT_EQ(h.s.hold, Reason::kTooFewMatches);  // a weak view does not steer
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_EQ(h.LastEvent(Event::kWeakViewArrival), nullptr);
  h.Steps(10);
  ASSERT_NE(h.LastEvent(Event::kWeakViewArrival), nullptr);
  EXPECT_EQ(h.LastEvent(Event::kWeakViewArrival)->node, 2u);
  EXPECT_EQ(h.LastEvent(Event::kHomingFailed), nullptr);
  ASSERT_TRUE(h.s.final_align);
  h.Step();
  EXPECT_GT(h.out.wheels.w_radps, 0);  // toward the node's heading 0, on odometry
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  h.in.odom.pose.theta_rad = 0.0;
  h.Steps(h.p.final_align_hold_cycles + 1);
  EXPECT_EQ(h.s.mode, Mode::kReady);
  EXPECT_EQ(h.s.reason, Reason::kGoalReached);
  EXPECT_EQ(h.s.current_node, 2u);
  const Pose2 m = MapPose(h.s, h.in.odom.pose);
  EXPECT_NEAR(m.x_m, 1.93, 1e-9);  // kept from odometry, not pinned to (2, 0)
  EXPECT_NEAR(m.y_m, 0.04, 1e-9);
}

// Each condition of the weak-view arrival, broken alone, leaves it a homing failure.
TEST(PhasesTest, AWeakViewIsNoArrivalWithoutEveryCondition) {
  struct Case {
    const char* what;
    int weak_floor;
    int matches;
    double error;
    Pose2 odom;
  };
  const Case cases[] = {
      {"off", 0, 9, 0.024, {1.93, 0.04, 0}},
      {"below the weak floor", 6, 5, 0.024, {1.93, 0.04, 0}},
      {"error above the exit threshold", 6, 9, 0.2, {1.93, 0.04, 0}},
      {"odometry 0.3 m off the node", 6, 9, 0.024, {1.7, 0.0, 0}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    Harness h;
    h.p.homing_min_matches = 12;
    h.p.homing_weak_view_min_matches = c.weak_floor;
    h.ToPoseStabilization();
    h.in.odom.pose = c.odom;
    h.SeeNode(2, c.matches, c.error);
    h.Steps(static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt) + 5);
    EXPECT_EQ(h.LastEvent(Event::kWeakViewArrival), nullptr);
    EXPECT_NE(h.LastEvent(Event::kHomingFailed), nullptr);
    EXPECT_EQ(h.s.mode, Mode::kLocalizing);
  }
  // Untrusted odometry (0: never trusted).
  Harness h;
  h.p.homing_min_matches = 12;
  h.p.homing_weak_view_min_matches = 6;
  h.p.odometry_trust_distance_m = 0;
  h.ToPoseStabilization();
  h.in.odom.pose = Pose2{1.93, 0.04, 0};
  h.SeeNode(2, 9, 0.024);
  h.Steps(static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt) + 5);
  EXPECT_EQ(h.LastEvent(Event::kWeakViewArrival), nullptr);
  EXPECT_NE(h.LastEvent(Event::kHomingFailed), nullptr);
}

// On the node a localization pinned the robot to, odometry cannot confirm anything (the pin put
// it there), so a weak view is an arrival only on an error down to the settling threshold;
// elsewhere the looser exit threshold with odometry's check holds, as before.
TEST(PhasesTest, AWeakViewOnTheNodeALocalizationPinnedNeedsTheSettlingError) {
  struct Case {
    const char* what;
    bool pinned;
    double error;
    bool arrives;
  };
  const Case cases[] = {
      {"pinned, settled error", true, 0.02, true},
      {"pinned, between the settling and exit thresholds", true, 0.08, false},
      {"not pinned, between the thresholds", false, 0.08, true},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    Harness h;
    h.p.homing_min_matches = 12;
    h.p.homing_weak_view_min_matches = 6;
    h.ToPoseStabilization();
    h.in.odom.pose = Pose2{1.98, 0.01, 0};
    if (c.pinned) h.s.localized_node = 2;  // a localization's pin that accepted the goal
    h.SeeNode(2, 9, c.error);
    h.Steps(static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt) + 5);
    EXPECT_EQ(h.LastEvent(Event::kWeakViewArrival) != nullptr, c.arrives);
    EXPECT_EQ(h.LastEvent(Event::kHomingFailed) != nullptr, !c.arrives);
  }
}

// A stop whose one-frame error never falls to the settling threshold, the frames' home vectors
// scattering about the node (a noisy view, Params::homing_plateau_*), settles on the mean of
// many frames once it has homed for homing_plateau_after_s, and only then; a view that sees a
// real displacement (the vectors agree), one too noisy (errors above the exit threshold), one
// that cannot certify arrival, a node seen well at its own place (or not known to be seen
// weakly), or the rule off, does not.
TEST(PhasesTest, ANoisyViewSettlesOnTheMeanOfManyFramesAfterTheDelay) {
  struct Case {
    const char* what;
    double after_s;
    double error;
    bool scattered;  // the home vector turns 36 deg a frame (ten of them average to zero)
    int matches;
    int reference;  // the node's own view's matches (the rule's bound: 40)
    bool settles;
  };
  const Case cases[] = {
      {"noisy about the node", 1.0, 0.07, true, 80, 30, true},
      {"a real displacement", 1.0, 0.07, false, 80, 30, false},
      {"too noisy", 1.0, 0.12, true, 80, 30, false},
      {"not certifiable", 1.0, 0.07, true, 15, 30, false},
      {"a well-seen node", 1.0, 0.07, true, 80, 40, false},
      {"an unknown reference", 1.0, 0.07, true, 80, 0, false},
      {"off", 0.0, 0.07, true, 80, 30, false},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    Harness h;
    h.p.homing_min_matches = 12;
    h.p.homing_plateau_after_s = c.after_s;
    h.p.homing_plateau_frames = 10;
    h.p.homing_timeout_s = 60.0;
    h.ToPoseStabilization();
    h.in.odom.pose = Pose2{1.99, 0.0, 0.0};
    h.in.visual.node_reference_matches = c.reference;  // certifiable from 12-20 matches
    const int before = static_cast<int>(0.9 / Harness::kDt);
    const int total = static_cast<int>(5.0 / Harness::kDt);
    bool settled_early = false;
    for (int i = 0; i < total; ++i) {
      const double a = c.scattered ? i * 36.0 * M_PI / 180.0 : 0.0;
      h.SeeNode(2, c.matches, c.error, std::cos(a), std::sin(a));
      h.Step();
      if (i < before && (h.s.settled || h.s.final_align)) settled_early = true;
    }
    EXPECT_FALSE(settled_early);
    EXPECT_EQ(h.LastEvent(Event::kHomingPlateau) != nullptr, c.settles);
    // Then the hold and the final alignment (already on the node's heading) end the leg.
    EXPECT_EQ(h.LastEvent(Event::kGoalReached) != nullptr, c.settles);
  }
}

TEST(PhasesTest, ShortCameraDropoutIsSurvived) {
  Harness h;
  h.ToPoseStabilization();
  h.SeeNode(2, 80, 0.5, 0.1, 0.0);
  h.Steps(20);
  ASSERT_GT(h.out.wheels.v_mps, 0);
  h.freeze_visual = true;  // camera gone for 2 s
  h.Steps(100);
  EXPECT_EQ(h.s.phase, Phase::kPoseStabilization);
  EXPECT_EQ(h.s.hold, Reason::kCameraStale);
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_EQ(h.out.wheels.w_radps, 0);
  h.freeze_visual = false;
  h.Steps(20);
  EXPECT_GT(h.out.wheels.v_mps, 0);
  EXPECT_EQ(h.s.hold, Reason::kNone);
}

TEST(PhasesTest, LongCameraOutageIsAHomingFailure) {
  Harness h;
  h.ToPoseStabilization();
  h.freeze_visual = true;
  h.Steps(static_cast<int>((h.p.homing_fail_timeout_s + 1) / Harness::kDt));
  EXPECT_EQ(h.s.mode, Mode::kLocalizing);
}

TEST(PhasesTest, PanFollowsTheCommandedMotion) {
  Harness h;
  h.ToAlignment();
  h.Steps(5);  // turning right in place
  EXPECT_LT(h.out.pan_target_rad, 0);
  h.Send(CommandKind::kStop);
  EXPECT_EQ(h.out.pan_target_rad, 0);
}

// Driving fast, the head sweeps about the direction of travel, so the grid sees people beside
// the robot's path; slow, it looks where the arc goes.
TEST(PhasesTest, PanSweepsToTheSidesWhileDrivingFast) {
  Harness h;
  h.p.pan_sweep_rad = 0.44;  // off by default (Params)
  h.ToGeneralPositioning();  // straight toward node 2, 2 m ahead
  double lo = 0, hi = 0;
  const int period = static_cast<int>(h.p.pan_sweep_period_s / Harness::kDt);
  for (int i = 0; i < 3 * period; ++i) {
    h.Step();
    if (h.out.wheels.v_mps < h.p.pan_sweep_min_speed_mps) continue;
    EXPECT_LE(std::fabs(h.out.pan_target_rad), h.p.pan_sweep_rad + 0.05);
    lo = std::min(lo, double{h.out.pan_target_rad});
    hi = std::max(hi, double{h.out.pan_target_rad});
  }
  EXPECT_LT(lo, -0.8 * h.p.pan_sweep_rad);
  EXPECT_GT(hi, 0.8 * h.p.pan_sweep_rad);
  h.p.pan_sweep_rad = 0;  // off: straight ahead
  h.Steps(3);
  EXPECT_NEAR(h.out.pan_target_rad, 0, 0.05);
}

}  // namespace
}  // namespace omninav::sm

namespace omninav::sm {
namespace {

TEST(PhasesTest, HomingSlowsForAnObstacleInTheWay) {
  testing::Harness h;
  h.ToPoseStabilization();
  h.SeeNode(2, 80, 0.5, 0.4, 0.0);
  h.Steps(30);
  const double free_v = h.out.wheels.v_mps;
  ASSERT_GT(free_v, 0);
  h.in.odom.pose = Pose2{0, 0, 0};  // the harness's wall is placed relative to the origin
  h.PutWallAhead(0.3);              // someone steps right in front
  h.Step();
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_EQ(h.s.hold, Reason::kObstacleBlocked);
  EXPECT_EQ(h.s.phase, Phase::kPoseStabilization);  // homing waits, it does not contour-follow
  h.ClearGrid();
  h.Steps(30);
  EXPECT_GT(h.out.wheels.v_mps, 0);
}

// Homing does not go round: held by what stands where the home vector points (a wall between the
// robot and a node beyond it) for Params::homing_held_timeout_s in all, it is a homing failure,
// which relocalizes, instead of standing there until homing_timeout_s.
TEST(PhasesTest, HomingHeldByAnObstacleForLongIsAHomingFailure) {
  testing::Harness h;
  h.ToPoseStabilization();
  h.in.odom.pose = Pose2{0, 0, 0};
  h.PutWallAhead(0.3);
  h.SeeNode(2, 80, 0.5, 0.4, 0.0);
  const int held = static_cast<int>(h.p.homing_held_timeout_s / Harness::kDt);
  h.Steps(held - 5);
  EXPECT_EQ(h.s.phase, Phase::kPoseStabilization);
  EXPECT_EQ(h.s.hold, Reason::kObstacleBlocked);
  h.ClearGrid();  // free for a moment: the held time is not reset
  h.Steps(10);
  EXPECT_EQ(h.s.phase, Phase::kPoseStabilization);
  h.PutWallAhead(0.3);
  h.Steps(10);
  EXPECT_EQ(h.s.mode, Mode::kLocalizing);
  EXPECT_NE(h.LastEvent(Event::kHomingFailed), nullptr);
}

// A node the route only passes through re-anchors odometry; when its homing fails and odometry
// is still trusted, the robot drives on to the next node instead of relocalizing.
TEST(PhasesTest, PassThroughHomingFailureDrivesOnToTheNextNode) {
  Harness h;
  h.ToGeneralPositioningOnTwoLegs();
  h.in.odom.pose = Pose2{1.9, 0.0, 0.0};  // within the arrival bound by odometry
  h.SeeNode(2, 5, 0.5);                   // but too few matches to home
  h.Step();
  ASSERT_EQ(h.s.phase, Phase::kPoseStabilization);
  h.ClearEffects();
  h.Steps(static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt) + 5);
  ASSERT_NE(h.LastEvent(Event::kHomingFailed), nullptr);
  EXPECT_EQ(h.s.mode, Mode::kNavigating);
  EXPECT_EQ(h.s.leg_index, 1);
  EXPECT_EQ(h.s.phase, Phase::kAlignment);
  EXPECT_EQ(h.Last(EffectKind::kLocalize), nullptr);
  EXPECT_EQ(h.s.relocalize_attempts, 0);
}

// ... but an approach to it that stalls (cycling in a corner beside a doorway) relocalizes: the
// next node lies beyond whatever stopped the robot, skipping to it would lead into the same corner.
TEST(PhasesTest, StalledApproachToAPassThroughNodeRelocalizes) {
  Harness h;
  h.ToGeneralPositioningOnTwoLegs();
  h.PutWallAhead(0.3);  // the harness's robot does not move: no progress
  h.ClearEffects();
  h.Steps(static_cast<int>(h.p.gp_no_progress_timeout_s / Harness::kDt) + 5);
  ASSERT_NE(h.LastEvent(Event::kHomingFailed), nullptr);
  EXPECT_EQ(h.s.mode, Mode::kLocalizing);
  EXPECT_NE(h.Last(EffectKind::kLocalize), nullptr);
  EXPECT_EQ(h.s.relocalize_attempts, 1);
}

// Homing at the goal fails and localization cannot tell the place either: with trusted
// odometry the robot replans from the goal node and homes onto it again.
TEST(PhasesTest, FailedLocalizationAfterGoalHomingFailureHomesAgain) {
  Harness h;
  h.ToPoseStabilization();
  h.SeeNode(2, 5, 0.5);
  h.Steps(static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt) + 5);
  ASSERT_EQ(h.s.mode, Mode::kLocalizing);
  EXPECT_TRUE(h.s.map_pose_known);  // odometry still knows roughly where the robot is
  h.ClearEffects();
  h.in.localization.request_id = h.s.pending_localize_request;
  h.in.localization.accepted = false;
  h.Step();
  EXPECT_EQ(h.s.mode, Mode::kNavigating);
  ASSERT_EQ(h.s.phase, Phase::kPlanning);
  const Effect plan = h.Get(EffectKind::kPlanRoute);
  EXPECT_EQ(plan.node, 2u);
  EXPECT_EQ(plan.other_node, 2u);
  Route r;
  r.request_id = plan.request_id;
  r.found = true;
  r.start_node = 2;
  r.start_pose = Pose2{2, 0, 0};
  h.SendRoute(r);
  EXPECT_EQ(h.s.phase, Phase::kPoseStabilization);
  EXPECT_EQ(h.s.leg_index, -1);
}

// Beyond the trusted distance a failure relocalizes and a failed localization asks again.
TEST(PhasesTest, UntrustedOdometryRelocalizes) {
  Harness h;
  h.p.odometry_trust_distance_m = 0;
  h.ToPoseStabilization();
  h.SeeNode(2, 5, 0.5);
  h.Steps(static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt) + 5);
  ASSERT_EQ(h.s.mode, Mode::kLocalizing);
  // No fallback node to replan from; the odometry pose stays as the lost recovery's guess.
  EXPECT_EQ(h.s.fallback_node, kNoNode);
  EXPECT_TRUE(h.s.map_pose_known);
  h.in.localization.request_id = h.s.pending_localize_request;
  h.in.localization.accepted = false;
  h.Step();
  EXPECT_EQ(h.s.mode, Mode::kLocalizing);
}

}  // namespace
}  // namespace omninav::sm
