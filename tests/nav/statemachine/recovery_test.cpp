// Table-driven tests of the two recoveries that keep a mission going without guessing the
// robot's node: a fault reset resumes the interrupted leg on odometry while odometry is trusted
// (else relocalizes), and an ambiguous localization between graph neighbours homes onto the
// best candidate and localizes again there, never accepting the candidate on its own.
#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include "tests/nav/statemachine/harness.h"

namespace omninav::sm {
namespace {

using testing::Harness;

bool SameMapPose(const Pose2& a, const Pose2& b) {
  return std::fabs(a.x_m - b.x_m) < 1e-9 && std::fabs(a.y_m - b.y_m) < 1e-9 &&
         std::fabs(a.theta_rad - b.theta_rad) < 1e-9;
}

TEST(RecoveryTest, FaultResetResumesTheLegOrRelocalizes) {
  struct Case {
    std::string name;
    std::function<void(Harness&)> reach;
    std::function<void(Harness&)> edit;  // before the fault
    Mode mode;                           // after the reset
    Phase phase;
  };
  const auto none = [](Harness&) {};
  const std::vector<Case> cases = {
      {"alignment", [](Harness& h) { h.ToAlignment(); }, none, Mode::kNavigating,
       Phase::kAlignment},
      {"general_positioning", [](Harness& h) { h.ToGeneralPositioning(); }, none, Mode::kNavigating,
       Phase::kGeneralPositioning},
      // Contour following restarts from GENERAL_POSITIONING (it turns to the target first).
      {"obstacle_avoidance", [](Harness& h) { h.ToObstacleAvoidance(); },
       [](Harness& h) { h.ClearGrid(); }, Mode::kNavigating, Phase::kGeneralPositioning},
      {"pose_stabilization", [](Harness& h) { h.ToPoseStabilization(); }, none, Mode::kNavigating,
       Phase::kPoseStabilization},
      // No leg was being driven: relocalize and replan as before.
      {"planning", [](Harness& h) { h.ToPlanning(); }, none, Mode::kLocalizing, Phase::kNone},
      // The unmeasured travel alone uses up the trust.
      {"untracked_travel_beyond_trust", [](Harness& h) { h.ToGeneralPositioning(); },
       [](Harness& h) { h.p.fault_untracked_travel_m = h.p.odometry_trust_distance_m + 0.1; },
       Mode::kLocalizing, Phase::kNone},
      {"odometry_never_trusted", [](Harness& h) { h.ToGeneralPositioning(); },
       [](Harness& h) { h.p.odometry_trust_distance_m = 0; }, Mode::kLocalizing, Phase::kNone},
      {"resume_off", [](Harness& h) { h.ToGeneralPositioning(); },
       [](Harness& h) { h.p.resume_goal_after_fault = false; }, Mode::kReady, Phase::kNone},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    Harness h;
    c.reach(h);
    c.edit(h);
    const Pose2 before = MapPose(h.s, h.in.odom.pose);
    const int leg = h.s.leg_index;
    h.ToFault();
    h.in.motor.fault = false;
    h.ClearEffects();
    h.Send(CommandKind::kResetFault);
    EXPECT_EQ(h.s.mode, c.mode);
    EXPECT_EQ(h.s.phase, c.phase);
    if (c.mode == Mode::kNavigating) {
      EXPECT_TRUE(h.s.has_goal);
      EXPECT_EQ(h.s.goal_node, 2u);
      EXPECT_EQ(h.s.leg_index, leg);  // the same leg of the same route
      EXPECT_TRUE(h.s.map_pose_known);
      EXPECT_TRUE(SameMapPose(MapPose(h.s, h.in.odom.pose), before));
      EXPECT_EQ(h.Last(EffectKind::kLocalize), nullptr);
      const Effect* ev = h.LastEvent(Event::kFaultResumed);
      ASSERT_NE(ev, nullptr);
      EXPECT_EQ(ev->node, 2u);
      EXPECT_EQ(h.s.vision_target_node, 2u);
    } else if (c.mode == Mode::kLocalizing) {
      EXPECT_TRUE(h.s.has_goal);
      EXPECT_FALSE(h.s.map_pose_known);
      EXPECT_EQ(h.s.current_node, kNoNode);
      EXPECT_NE(h.Last(EffectKind::kLocalize), nullptr);
    }
  }
}

TEST(RecoveryTest, EachFaultCountsItsUntrackedTravel) {
  Harness h;
  h.p.odometry_trust_distance_m = 0.5;
  h.p.fault_untracked_travel_m = 0.3;
  h.ToGeneralPositioning();
  h.ToFault();
  h.in.motor.fault = false;
  h.Send(CommandKind::kResetFault);
  ASSERT_EQ(h.s.mode, Mode::kNavigating);  // 0.3 m of 0.5 m
  h.ToFault();
  h.in.motor.fault = false;
  h.Send(CommandKind::kResetFault);
  EXPECT_EQ(h.s.mode, Mode::kLocalizing);  // 0.6 m: no longer trusted
}

// Goto node 5 while lost; the localizer answers "ambiguous between 3 and 4" as configured.
struct Ambiguous {
  bool adjacent = true;
  uint8_t candidates = 2;
};
void AnswerAmbiguous(Harness& h, const Ambiguous& a) {
  const uint32_t id = h.LastId(EffectKind::kLocalize);
  h.ClearEffects();  // what the answer causes, only
  LocalizationInput& li = h.in.localization;
  li = LocalizationInput{};
  li.request_id = id;
  li.accepted = false;
  li.node = 3;  // the best candidate, as the localizer reports it
  li.node_pose = Pose2{1.0, 0.0, 0.0};
  li.ratio = 0.85f;
  li.num_candidates = a.candidates;
  li.candidates = {3, 4, 0, 0};
  li.best_two_adjacent = a.adjacent;
  h.Step();
}
void GotoWhileLost(Harness& h) {
  Command c;
  c.kind = CommandKind::kGoto;
  c.node = 5;
  h.Send(c);
  ASSERT_EQ(h.s.mode, Mode::kLocalizing);
}

TEST(RecoveryTest, AmbiguousLocalizationWhenConfirmByHoming) {
  struct Case {
    std::string name;
    std::function<void(Harness&)> setup;  // reaches LOCALIZING
    Ambiguous answer;
    Mode mode;
    Phase phase;
  };
  const std::vector<Case> cases = {
      {"neighbours_on_a_mission", GotoWhileLost, {}, Mode::kNavigating, Phase::kPoseStabilization},
      {"not_neighbours", GotoWhileLost, {false, 2}, Mode::kLocalizing, Phase::kNone},
      {"one_candidate", GotoWhileLost, {true, 1}, Mode::kLocalizing, Phase::kNone},
      {"switched_off",
       [](Harness& h) {
         h.p.confirm_ambiguous_by_homing = false;
         GotoWhileLost(h);
       },
       {},
       Mode::kLocalizing,
       Phase::kNone},
      {"attempts_used_up",
       [](Harness& h) {
         h.p.relocalize_max_attempts = 0;
         GotoWhileLost(h);
       },
       {},
       Mode::kReady,
       Phase::kNone},
      // A plain `omninav localize` has no goal to drive for: it only reports.
      {"no_goal",
       [](Harness& h) { h.Send(CommandKind::kLocalize); },
       {},
       Mode::kReady,
       Phase::kNone},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    Harness h;
    c.setup(h);
    AnswerAmbiguous(h, c.answer);
    EXPECT_EQ(h.s.mode, c.mode);
    EXPECT_EQ(h.s.phase, c.phase);
    // Whatever happens, the ambiguous answer sets neither the node nor the map pose.
    EXPECT_EQ(h.s.current_node, kNoNode);
    EXPECT_FALSE(h.s.map_pose_known);
    const bool confirming = c.mode == Mode::kNavigating;
    EXPECT_EQ(h.s.confirm_node, confirming ? 3u : kNoNode);
    EXPECT_EQ(h.LastEvent(Event::kConfirmByHoming) != nullptr, confirming);
    if (confirming) {
      EXPECT_EQ(h.s.vision_target_node, 3u);  // the vision thread matches the candidate
      EXPECT_TRUE(h.s.vision_wanted);
      EXPECT_EQ(h.s.goal_node, 5u);
    }
  }
}

TEST(RecoveryTest, ConfirmHomingThenOnlyARatioTestPassAccepts) {
  Harness h;
  GotoWhileLost(h);
  AnswerAmbiguous(h, {});
  ASSERT_EQ(h.s.phase, Phase::kPoseStabilization);
  h.SeeNode(3, 80, 0.5, 0.1, 0.0);  // far from the candidate: Eq. 4 drives toward it
  h.Steps(5);
  EXPECT_GT(h.out.wheels.v_mps, 0);
  EXPECT_EQ(h.s.current_node, kNoNode);
  h.ClearEffects();
  h.SeeNode(3, 80, 0.0);  // converged (looser waypoint thresholds, no final heading)
  h.Steps(h.p.homing_done_hold_cycles + 2);
  ASSERT_EQ(h.s.mode, Mode::kLocalizing);
  EXPECT_EQ(h.s.current_node, kNoNode);  // converging proves nothing by itself
  EXPECT_FALSE(h.s.map_pose_known);
  EXPECT_EQ(h.LastEvent(Event::kLegDone), nullptr);
  EXPECT_EQ(h.LastEvent(Event::kGoalReached), nullptr);
  EXPECT_TRUE(h.s.has_goal);

  // Still ambiguous there: another confirmation (bounded by the attempts), no acceptance.
  AnswerAmbiguous(h, {});
  ASSERT_EQ(h.s.phase, Phase::kPoseStabilization);
  EXPECT_EQ(h.s.current_node, kNoNode);
  h.Steps(h.p.homing_done_hold_cycles + 2);
  ASSERT_EQ(h.s.mode, Mode::kLocalizing);

  // Decided: the node is accepted and the goal planned from it.
  LocalizationInput& li = h.in.localization;
  li = LocalizationInput{};
  li.request_id = h.LastId(EffectKind::kLocalize);
  li.accepted = true;
  li.node = 4;
  li.node_pose = Pose2{2.0, 0.0, 0.0};
  li.ratio = 0.4f;
  h.Step();
  EXPECT_EQ(h.s.mode, Mode::kNavigating);
  EXPECT_EQ(h.s.phase, Phase::kPlanning);
  EXPECT_EQ(h.s.current_node, 4u);
  EXPECT_EQ(h.s.confirm_node, kNoNode);
  const Effect* plan = h.Last(EffectKind::kPlanRoute);
  ASSERT_NE(plan, nullptr);
  EXPECT_EQ(plan->node, 4u);
  EXPECT_EQ(plan->other_node, 5u);
}

TEST(RecoveryTest, ConfirmHomingFailureLocalizesAgainWithoutAFallback) {
  Harness h;
  GotoWhileLost(h);
  AnswerAmbiguous(h, {});
  ASSERT_EQ(h.s.phase, Phase::kPoseStabilization);
  h.ClearEffects();
  h.SeeNode(3, 2, 0.5);  // the candidate is not in view: homing is lost
  h.Steps(static_cast<int>(h.p.homing_fail_timeout_s / Harness::kDt) + 5);
  ASSERT_EQ(h.s.mode, Mode::kLocalizing);
  ASSERT_NE(h.LastEvent(Event::kHomingFailed), nullptr);
  EXPECT_EQ(h.s.confirm_node, kNoNode);
  EXPECT_EQ(h.s.current_node, kNoNode);
  EXPECT_EQ(h.s.fallback_node, kNoNode);  // a refusal must not fall back onto the candidate
  EXPECT_FALSE(h.s.map_pose_known);
  // The next refusal is not turned into the candidate either.
  AnswerAmbiguous(h, {false, 2});
  EXPECT_EQ(h.s.current_node, kNoNode);
  EXPECT_NE(h.s.mode, Mode::kNavigating);
}

TEST(RecoveryTest, FaultWhileConfirmingRelocalizesAfterTheReset) {
  Harness h;
  GotoWhileLost(h);
  AnswerAmbiguous(h, {});
  ASSERT_EQ(h.s.phase, Phase::kPoseStabilization);
  h.ToFault();
  EXPECT_EQ(h.s.confirm_node, kNoNode);
  h.in.motor.fault = false;
  h.Send(CommandKind::kResetFault);
  EXPECT_EQ(h.s.mode, Mode::kLocalizing);  // no map pose to resume on
  EXPECT_EQ(h.s.current_node, kNoNode);
}

}  // namespace
}  // namespace omninav::sm
