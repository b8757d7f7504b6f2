// Tests of what the state machine does when the view and odometry disagree or the view tells
// nothing: a localization far from trusted odometry is confirmed by homing before it is
// believed; a robot that recognises nothing drives on its odometry guess to a node near it
// (the planner picks it) instead of giving up; a goal that is the route's start is stabilized
// with its heading.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/nav/statemachine/harness.h"

namespace omninav::sm {
namespace {

using testing::Harness;

double Distance(const Pose2& a, const Pose2& b) {
  return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
}

// Homing onto node 2 (the goal, at (2, 0)) from (1.9, 0) loses the view: the homing failure
// relocalizes with the goal kept.
void ToRelocalizingAfterHomingFailure(Harness& h) {
  h.ToPoseStabilization();
  h.SeeNode(2, 5, 0.5);
  h.Steps(static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt) + 5);
  ASSERT_EQ(h.s.mode, Mode::kLocalizing);
  ASSERT_NE(h.LastEvent(Event::kHomingFailed), nullptr);
  h.ClearEffects();
}

void Answer(Harness& h, bool accepted, uint32_t node, Pose2 node_pose) {
  LocalizationInput& li = h.in.localization;
  li = LocalizationInput{};
  li.request_id = h.s.pending_localize_request;
  ASSERT_NE(li.request_id, 0u);
  li.accepted = accepted;
  li.node = node;
  li.node_pose = node_pose;
  li.num_candidates = node == kNoNode ? 0 : 1;
  li.candidates = {node, 0, 0, 0};
  li.rotation_valid = true;
  h.Step();
}

// The planner's answer to a lost robot's request: first to node 3 at `near`, the node it picked
// near the guess, then on to the goal, node 2 at (2, 0).
Route GuessRoute(uint32_t request_id, Pose2 near) {
  Route r;
  r.request_id = request_id;
  r.found = true;
  r.start_node = 3;
  r.start_pose = near;
  r.num_legs = 2;
  r.legs[0].to_node = 3;
  r.legs[0].target = near;
  r.legs[1].to_node = 2;
  r.legs[1].target = Pose2{2, 0, 0};
  r.legs[1].has_target_heading = true;
  return r;
}

TEST(LostTest, ALocalizationNearTrustedOdometryIsBelievedAtOnce) {
  Harness h;
  ToRelocalizingAfterHomingFailure(h);
  ASSERT_TRUE(h.s.map_pose_known);
  Answer(h, true, 3, Pose2{2.5, 0.5, 0});  // 0.8 m from odometry's (1.9, 0)
  EXPECT_EQ(h.s.phase, Phase::kPlanning);
  EXPECT_EQ(h.s.current_node, 3u);
  EXPECT_EQ(h.LastEvent(Event::kLocalizationDisputed), nullptr);
}

// The apartment roam, seed 2: from the corridor the view named node 10 through a bedroom door,
// 1.59 m from trusted odometry after about 3 m since the pin, inside the old bound of 1.5 m +
// 0.1 m per metre; believed, the map pose was 1.7 m wrong for two targets. Here nothing was
// driven since the pin, so 1.3 m is the same margin: such an answer is confirmed by homing.
TEST(LostTest, ALocalizationThroughADoorwayIsConfirmedByHoming) {
  Harness h;
  ToRelocalizingAfterHomingFailure(h);
  ASSERT_LT(h.s.odom_since_pin_m, 0.5);
  const Pose2 before = MapPose(h.s, h.in.odom.pose);
  Answer(h, true, 10, Pose2{before.x_m + 0.35, before.y_m + 1.25, 0});  // 1.3 m away
  ASSERT_NE(h.LastEvent(Event::kLocalizationDisputed), nullptr);
  EXPECT_EQ(h.s.phase, Phase::kPoseStabilization);
  EXPECT_EQ(h.s.confirm_node, 10u);
  EXPECT_EQ(h.s.current_node, kNoNode);
  EXPECT_LT(Distance(MapPose(h.s, h.in.odom.pose), before), 1e-9);
}

TEST(LostTest, ALocalizationFarFromTrustedOdometryIsConfirmedByHoming) {
  Harness h;
  ToRelocalizingAfterHomingFailure(h);
  const Pose2 before = MapPose(h.s, h.in.odom.pose);
  Answer(h, true, 7, Pose2{10, 0, 0});  // a view through a doorway, 8 m away
  ASSERT_NE(h.LastEvent(Event::kLocalizationDisputed), nullptr);
  EXPECT_EQ(h.s.mode, Mode::kNavigating);
  EXPECT_EQ(h.s.phase, Phase::kPoseStabilization);
  EXPECT_EQ(h.s.confirm_node, 7u);
  EXPECT_EQ(h.s.vision_target_node, 7u);
  EXPECT_EQ(h.s.current_node, kNoNode);  // not believed yet
  EXPECT_LT(Distance(MapPose(h.s, h.in.odom.pose), before), 1e-9);

  // Homing got there and the view names it again: now it is believed.
  h.SeeNode(7, 80, 0.0);
  h.Steps(h.p.homing_done_hold_cycles + 2);
  ASSERT_EQ(h.s.mode, Mode::kLocalizing);
  Answer(h, true, 7, Pose2{10, 0, 0});
  EXPECT_EQ(h.s.phase, Phase::kPlanning);
  EXPECT_EQ(h.s.current_node, 7u);
  EXPECT_LT(Distance(MapPose(h.s, h.in.odom.pose), Pose2{10, 0, 0}), 1e-9);
  EXPECT_EQ(h.s.disputed_node, kNoNode);
}

// A localization puts the robot on the node it recognised, wherever near it the robot stood:
// homing onto that node then travels that offset, and odometry since that pin is no reason to
// refuse where homing settles.
TEST(LostTest, HomingAfterALocalizationPinIsNotCheckedAgainstOdometry) {
  Harness h;
  ToRelocalizingAfterHomingFailure(h);
  Answer(h, true, 3, Pose2{2.5, 0.5, 0});  // believed at once (0.8 m from odometry)
  ASSERT_EQ(h.s.phase, Phase::kPlanning);
  h.p.stabilize_at_start = true;
  Route r;
  r.request_id = h.Get(EffectKind::kPlanRoute).request_id;
  r.found = true;
  r.start_node = 3;
  r.start_pose = Pose2{2.5, 0.5, 0};
  r.num_legs = 1;
  r.legs[0].to_node = 2;
  r.legs[0].target = Pose2{2, 0, 0};
  r.legs[0].has_target_heading = true;
  h.SendRoute(r);
  ASSERT_EQ(h.s.phase, Phase::kPoseStabilization);
  ASSERT_EQ(h.s.vision_target_node, 3u);
  // The robot really stood 0.7 m from node 3: homing drives it there, then settles.
  h.in.odom.pose.x_m += 0.7;
  h.SeeNode(3, 80, 0.0);
  h.Steps(h.p.homing_done_hold_cycles + 2);
  EXPECT_EQ(h.LastEvent(Event::kHomingDisagreesWithOdometry), nullptr);
  EXPECT_EQ(h.s.leg_index, 0);  // believed: on to the leg to node 2
  EXPECT_LT(Distance(MapPose(h.s, h.in.odom.pose), Pose2{2.5, 0.5, 0}), 1e-9);  // pinned there
  EXPECT_EQ(h.s.localized_node, kNoNode);
}

TEST(LostTest, AFailedConfirmationKeepsTheOdometryPose) {
  Harness h;
  ToRelocalizingAfterHomingFailure(h);
  const Pose2 before = MapPose(h.s, h.in.odom.pose);
  Answer(h, true, 7, Pose2{10, 0, 0});
  ASSERT_EQ(h.s.confirm_node, 7u);
  h.SeeNode(7, 2, 0.5);  // node 7 is not really in view
  h.Steps(static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt) + 5);
  ASSERT_EQ(h.s.mode, Mode::kLocalizing);
  EXPECT_TRUE(h.s.map_pose_known);
  EXPECT_LT(Distance(MapPose(h.s, h.in.odom.pose), before), 1e-9);
  EXPECT_EQ(h.s.fallback_node, 2u);  // still the node homing last failed at, not node 7
  EXPECT_EQ(h.s.disputed_node, kNoNode);
  // The attempts are used up (homing, dispute, homing): the same answer again is a failed
  // localization, and trusted odometry replans from the fallback node.
  ASSERT_EQ(h.s.relocalize_attempts, h.p.relocalize_max_attempts);
  h.ClearEffects();
  Answer(h, true, 7, Pose2{10, 0, 0});
  EXPECT_EQ(h.s.phase, Phase::kPlanning);
  EXPECT_EQ(h.s.current_node, 2u);
  EXPECT_EQ(h.Get(EffectKind::kPlanRoute).node, 2u);
}

TEST(LostTest, NothingRecognisedDrivesOnOdometryToANodeThePlannerPicks) {
  Harness h;
  h.p.odometry_trust_distance_m = 0;  // never trusted: no fallback node
  ToRelocalizingAfterHomingFailure(h);
  EXPECT_TRUE(h.s.map_pose_known);  // a guess, not trusted
  EXPECT_EQ(h.s.fallback_node, kNoNode);
  const int delay_steps = static_cast<int>(h.p.relocalize_retry_delay_s / Harness::kDt) + 2;
  for (int i = 0; i < 10 && h.Last(EffectKind::kPlanRoute) == nullptr; ++i) {
    ASSERT_EQ(h.s.mode, Mode::kLocalizing) << i;
    Answer(h, false, kNoNode, Pose2{});
    if (h.s.mode == Mode::kLocalizing) h.Steps(delay_steps);
  }
  ASSERT_NE(h.LastEvent(Event::kLostRecovery), nullptr);
  const Effect plan = h.Get(EffectKind::kPlanRoute);
  EXPECT_EQ(plan.node, kNoNode);  // from the pose, not from a node
  EXPECT_EQ(plan.other_node, 2u);
  EXPECT_LT(Distance(plan.pose, MapPose(h.s, h.in.odom.pose)), 1e-9);
  EXPECT_EQ(h.s.phase, Phase::kPlanning);

  // The planner's route: first to node 3 near the guess, then on to the goal.
  h.SendRoute(GuessRoute(plan.request_id, Pose2{1.0, 1.0, 0}));
  EXPECT_EQ(h.s.phase, Phase::kAlignment);  // driven to node 3, not homed onto from here
  EXPECT_EQ(h.s.leg_index, 0);
  EXPECT_EQ(h.s.lost_recoveries, 1);

  // Homing at node 3 fails too: on the guess's route it is passed like a trusted pass-through,
  // along the edge to the next node, instead of relocalizing where nothing was recognised.
  h.in.odom.pose = Pose2{0.5, 0.5, M_PI / 4};  // facing node 3
  h.Steps(h.p.align_hold_cycles + 2);
  ASSERT_EQ(h.s.phase, Phase::kGeneralPositioning);
  h.in.odom.pose = Pose2{0.97, 0.97, M_PI / 4};
  h.Step();
  ASSERT_EQ(h.s.phase, Phase::kPoseStabilization);
  h.ClearEffects();
  h.SeeNode(3, 5, 0.5);
  h.Steps(static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt) + 5);
  EXPECT_NE(h.LastEvent(Event::kHomingFailed), nullptr);
  EXPECT_EQ(h.s.mode, Mode::kNavigating);
  EXPECT_EQ(h.s.leg_index, 1);
  EXPECT_EQ(h.s.current_node, 3u);
  EXPECT_EQ(h.Last(EffectKind::kLocalize), nullptr);
}

// The first leg of the lost robot's route is no taught edge but a straight line from the guess
// to the node the planner picked, often through a wall: contour following there keeps going
// round, as far off that line as the wall's outline leads, where on an edge the leash would
// turn it back (apartment roam, seed 3: lost in a bedroom beside a corridor node, the robot
// paced a metre of the wall, turned back at the leash each time, the door 1.5 m away).
TEST(LostTest, TheLostRobotsFirstLegHasNoLeash) {
  Harness h;
  h.p.relocalize_max_attempts = 0;
  h.ToPoseStabilization();
  h.SeeNode(2, 5, 0.5);
  h.Steps(static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt) + 5);
  ASSERT_NE(h.LastEvent(Event::kLostRecovery), nullptr);
  const Effect plan = h.Get(EffectKind::kPlanRoute);
  h.in.odom.pose = Pose2{1.9, 0, 0};  // facing node 3, which the planner picked at (3.9, 0)
  h.ClearEffects();
  h.SendRoute(GuessRoute(plan.request_id, Pose2{3.9, 0, 0}));
  ASSERT_TRUE(h.s.on_recovery_route);
  h.Steps(h.p.align_hold_cycles + 2);
  ASSERT_EQ(h.s.phase, Phase::kGeneralPositioning);
  ASSERT_EQ(h.s.leg_index, 0);
  h.in.odom.pose = Pose2{0, 0, 0};  // the wall ahead is placed relative to the odometry origin
  h.PutWallAhead(0.6);
  h.WaitForObstacleAvoidance();
  const int side = h.s.avoid_side;
  for (double off : {0.6, 1.0, 1.5}) {  // along the wall, far beyond leash and cap
    h.in.odom.pose = Pose2{0, -side * off, 0};
    h.Step();
    EXPECT_EQ(h.s.phase, Phase::kObstacleAvoidance) << off;
    EXPECT_EQ(h.s.avoid_side, side) << off;
  }
}

TEST(LostTest, HomingThatFailsOutOfAttemptsDrivesOnTheGuessToANodeThePlannerPicks) {
  Harness h;
  h.p.relocalize_max_attempts = 0;  // this homing failure is the last attempt
  h.ToPoseStabilization();
  h.SeeNode(2, 5, 0.5);
  h.Steps(static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt) + 5);
  ASSERT_NE(h.LastEvent(Event::kHomingFailed), nullptr);
  ASSERT_NE(h.LastEvent(Event::kLostRecovery), nullptr);
  EXPECT_EQ(h.s.mode, Mode::kNavigating);
  EXPECT_EQ(h.s.phase, Phase::kPlanning);
  EXPECT_EQ(h.s.lost_recoveries, 1);
  const Effect plan = h.Get(EffectKind::kPlanRoute);
  EXPECT_EQ(plan.node, kNoNode);
  EXPECT_EQ(plan.other_node, 2u);
  EXPECT_LT(Distance(plan.pose, MapPose(h.s, h.in.odom.pose)), 1e-9);

  // Out of recoveries too: the goal is given up.
  h.p.lost_recovery_max_attempts = 1;
  h.SendRoute(h.OneLegRoute(Pose2{2, 0, 0}));  // the planner's route to the goal, node 2
  h.in.odom.pose = Pose2{1.95, 0, 0};
  for (int i = 0; i < 400 && h.s.phase != Phase::kPoseStabilization; ++i) h.Step();
  ASSERT_EQ(h.s.phase, Phase::kPoseStabilization);
  h.SeeNode(2, 5, 0.5);
  h.Steps(static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt) + 5);
  EXPECT_EQ(h.s.mode, Mode::kReady);
  EXPECT_EQ(h.s.reason, Reason::kRelocalizeExhausted);
}

TEST(LostTest, NoRecoveryWithoutAGuessOrWhenSwitchedOff) {
  for (const bool switched_off : {false, true}) {
    SCOPED_TRACE(switched_off ? "switched off" : "never localized");
    Harness h;
    h.p.relocalize_max_attempts = 0;
    if (switched_off) {
      h.p.odometry_trust_distance_m = 0;
      h.p.lost_recovery_max_attempts = 0;
      h.p.relocalize_max_attempts = 1;  // the homing failure's
      ToRelocalizingAfterHomingFailure(h);
    } else {
      Command c;
      c.kind = CommandKind::kGoto;
      c.node = 5;
      h.Send(c);
      ASSERT_EQ(h.s.mode, Mode::kLocalizing);
      ASSERT_FALSE(h.s.map_pose_known);
    }
    Answer(h, false, kNoNode, Pose2{});
    EXPECT_EQ(h.s.mode, Mode::kReady);
    EXPECT_EQ(h.s.reason, Reason::kLocalizationFailed);
    EXPECT_EQ(h.LastEvent(Event::kLostRecovery), nullptr);
  }
}

TEST(LostTest, AGotoFromTheGoalNodeEndsWithItsHeading) {
  Harness h;
  h.ToReadyLocalized();
  Command c;
  c.kind = CommandKind::kGoto;
  c.node = 1;
  h.Send(c);
  ASSERT_EQ(h.s.phase, Phase::kPlanning);
  Route r;
  r.request_id = h.LastId(EffectKind::kPlanRoute);
  r.found = true;
  r.start_node = 1;
  r.start_pose = Pose2{0, 0, 1.2};  // the planner's route from a node to itself: no legs
  h.SendRoute(r);
  ASSERT_EQ(h.s.phase, Phase::kPoseStabilization);
  EXPECT_TRUE(h.s.route.start_has_heading);
  h.SeeNode(1, 80, 0.0);
  h.Steps(h.p.homing_done_hold_cycles + 2);
  EXPECT_TRUE(h.s.final_align);  // turns to the node's heading before reporting the goal
  EXPECT_EQ(h.LastEvent(Event::kGoalReached), nullptr);
}

}  // namespace
}  // namespace omninav::sm
