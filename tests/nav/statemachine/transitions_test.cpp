// Table-driven tests of the state machine's mode transitions: mapping, localization, planning,
// stop and fault from every state, teleoperation, parameter validation.
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <string>

#include "tests/nav/statemachine/harness.h"

namespace omninav::sm {
namespace {

using testing::Harness;

TEST(TransitionsTest, StartsReadyAndStill) {
  Harness h;
  h.Step();
  EXPECT_EQ(h.s.mode, Mode::kReady);
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_EQ(h.out.wheels.w_radps, 0);
  EXPECT_EQ(h.out.effects.count, 0);
}

TEST(TransitionsTest, NewMapStoresFirstNodeThenChainsNodes) {
  Harness h;
  h.in.odom.pose = Pose2{1.0, 2.0, 0.5};
  h.ToMapping();
  const Effect first_copy = h.Get(EffectKind::kStoreNode);  // effects are cleared below
  const Effect* first = &first_copy;
  EXPECT_EQ(first->node, kNoNode);         // first node of a new graph connects to nothing
  EXPECT_DOUBLE_EQ(first->pose.x_m, 1.0);  // new graph: map frame = odometry frame
  EXPECT_DOUBLE_EQ(first->pose.theta_rad, 0.5);

  // A second request before storage answered is refused (no dangling edge).
  h.ClearEffects();
  h.Send(CommandKind::kAddNode);
  EXPECT_EQ(h.Last(EffectKind::kStoreNode), nullptr);
  EXPECT_NE(h.LastEvent(Event::kCommandRejected), nullptr);
  EXPECT_EQ(h.s.reason, Reason::kNodeStorePending);

  Command ack;
  ack.kind = CommandKind::kNodeStored;
  ack.request_id = first->request_id;
  ack.node = 7;
  ack.ok = true;
  h.Send(ack);
  EXPECT_EQ(h.s.previous_node, 7u);
  EXPECT_EQ(h.s.current_node, 7u);

  h.in.odom.pose = Pose2{3.0, 2.0, 0.0};
  h.ClearEffects();
  Command add;
  add.kind = CommandKind::kAddNode;
  std::snprintf(add.name, sizeof(add.name), "%s", "hall");
  h.Send(add);
  const Effect* second = h.Last(EffectKind::kStoreNode);
  ASSERT_NE(second, nullptr);
  EXPECT_STREQ(second->name, "hall");  // the name travels with the store request
  EXPECT_STREQ(first->name, "");       // the first node (map start) is named by the store
  EXPECT_EQ(second->node, 7u);         // connected to the previous node
  EXPECT_DOUBLE_EQ(second->pose.x_m, 3.0);
  EXPECT_NE(second->request_id, first->request_id);

  h.Send(CommandKind::kStopMapping);
  EXPECT_EQ(h.s.mode, Mode::kReady);
}

TEST(TransitionsTest, MappingFromExistingNodePinsItsPose) {
  Harness h;
  h.in.odom.pose = Pose2{10.0, 10.0, 0.0};  // odometry drifted far from the map frame
  Command c;
  c.kind = CommandKind::kStartMapping;
  c.from_existing = true;
  c.node = 4;
  c.node_pose = Pose2{1.0, 1.0, M_PI / 2};
  h.Send(c);
  ASSERT_EQ(h.s.mode, Mode::kMapping);
  EXPECT_EQ(h.Last(EffectKind::kStoreNode), nullptr);  // the node exists already
  h.in.odom.pose = Pose2{11.0, 10.0, 0.0};             // one metre forward in odometry
  h.Send(CommandKind::kAddNode);
  const Effect* e = h.Last(EffectKind::kStoreNode);
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->node, 4u);
  EXPECT_NEAR(e->pose.x_m, 1.0, 1e-9);  // forward = +y in the map (node faces pi/2)
  EXPECT_NEAR(e->pose.y_m, 2.0, 1e-9);
  EXPECT_NEAR(e->pose.theta_rad, M_PI / 2, 1e-9);
}

TEST(TransitionsTest, FailedStoreKeepsPreviousNode) {
  Harness h;
  h.ToMapping();
  const Effect first_copy = h.Get(EffectKind::kStoreNode);
  const Effect* first = &first_copy;
  Command ack;
  ack.kind = CommandKind::kNodeStored;
  ack.request_id = first->request_id;
  ack.ok = false;
  h.Send(ack);
  EXPECT_EQ(h.s.previous_node, kNoNode);
  EXPECT_EQ(h.s.reason, Reason::kNodeStoreFailed);
  EXPECT_NE(h.LastEvent(Event::kNodeStoreFailed), nullptr);
  h.Send(CommandKind::kAddNode);  // may try again
  EXPECT_NE(h.LastId(EffectKind::kStoreNode), first->request_id);
}

TEST(TransitionsTest, LocalizationAcceptedRejectedAndTimeout) {
  {
    Harness h;
    h.ToReadyLocalized(0.3);
    EXPECT_TRUE(h.s.map_pose_known);
    EXPECT_NEAR(MapPose(h.s, h.in.odom.pose).theta_rad, 0.3, 1e-6);
    EXPECT_NE(h.LastEvent(Event::kLocalized), nullptr);
  }
  {
    Harness h;
    h.Send(CommandKind::kLocalize);
    const uint32_t id = h.LastId(EffectKind::kLocalize);
    h.in.localization.request_id = id + 5;  // someone else's answer: ignored
    h.in.localization.accepted = true;
    h.in.localization.node = 3;
    h.Step();
    EXPECT_EQ(h.s.mode, Mode::kLocalizing);
    h.in.localization.request_id = id;
    h.in.localization.accepted = false;
    h.in.localization.num_candidates = 2;
    h.in.localization.candidates = {5, 6, 0, 0};
    h.Step();
    EXPECT_EQ(h.s.mode, Mode::kReady);
    EXPECT_EQ(h.s.reason, Reason::kLocalizationFailed);
    const Effect* ev = h.LastEvent(Event::kLocalizationFailed);
    ASSERT_NE(ev, nullptr);
    EXPECT_EQ(ev->node, 5u);
    EXPECT_EQ(ev->other_node, 6u);
    EXPECT_EQ(h.s.current_node, kNoNode);
  }
  {
    Harness h;
    h.Send(CommandKind::kLocalize);
    const int n = static_cast<int>(h.p.localize_timeout_s / Harness::kDt) + 2;
    h.Steps(n);
    EXPECT_EQ(h.s.mode, Mode::kReady);
    EXPECT_EQ(h.s.reason, Reason::kLocalizationTimeout);
  }
}

TEST(TransitionsTest, GotoWhenLostLocalizesThenPlans) {
  Harness h;
  Command c;
  c.kind = CommandKind::kGoto;
  c.node = 9;
  h.Send(c);
  ASSERT_EQ(h.s.mode, Mode::kLocalizing);
  h.in.localization.request_id = h.LastId(EffectKind::kLocalize);
  h.in.localization.accepted = true;
  h.in.localization.node = 2;
  h.Step();
  EXPECT_EQ(h.s.mode, Mode::kNavigating);
  EXPECT_EQ(h.s.phase, Phase::kPlanning);
  const Effect* plan = h.Last(EffectKind::kPlanRoute);
  ASSERT_NE(plan, nullptr);
  EXPECT_EQ(plan->node, 2u);
  EXPECT_EQ(plan->other_node, 9u);
}

TEST(TransitionsTest, PlanningAnswers) {
  struct Case {
    std::string name;
    std::function<void(Harness&, Route&)> edit;
    Mode mode;
    Phase phase;
    Reason reason;
  };
  const std::vector<Case> cases = {
      {"found_stabilize_first", [](Harness&, Route&) {}, Mode::kNavigating,
       Phase::kPoseStabilization, Reason::kNone},
      {"found_align_first", [](Harness& h, Route&) { h.p.stabilize_at_start = false; },
       Mode::kNavigating, Phase::kAlignment, Reason::kNone},
      {"no_path", [](Harness&, Route& r) { r.found = false; }, Mode::kReady, Phase::kNone,
       Reason::kNoRoute},
      {"already_there",
       [](Harness& h, Route& r) {
         h.p.stabilize_at_start = false;
         r.num_legs = 0;
       },
       Mode::kReady, Phase::kNone, Reason::kGoalReached},
      {"stale_answer", [](Harness&, Route& r) { r.request_id += 100; }, Mode::kNavigating,
       Phase::kPlanning, Reason::kCommandRejected},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    Harness h;
    h.ToPlanning();
    Route r = h.OneLegRoute(Pose2{2, 0, 0});
    c.edit(h, r);
    h.SendRoute(r);
    EXPECT_EQ(h.s.mode, c.mode);
    EXPECT_EQ(h.s.phase, c.phase);
    EXPECT_EQ(h.s.reason, c.reason);
  }
}

TEST(TransitionsTest, PlanTimeout) {
  Harness h;
  h.ToPlanning();
  h.Steps(static_cast<int>(h.p.plan_timeout_s / Harness::kDt) + 2);
  EXPECT_EQ(h.s.mode, Mode::kReady);
  EXPECT_EQ(h.s.reason, Reason::kPlanTimeout);
}

// Every state the machine can be in, reached through commands.
struct Reach {
  const char* name;
  std::function<void(Harness&)> go;
};
std::vector<Reach> AllStates() {
  return {
      {"READY", [](Harness& h) { h.Step(); }},
      {"MAPPING", [](Harness& h) { h.ToMapping(); }},
      {"LOCALIZING", [](Harness& h) { h.Send(CommandKind::kLocalize); }},
      {"PLANNING", [](Harness& h) { h.ToPlanning(); }},
      {"ALIGNMENT", [](Harness& h) { h.ToAlignment(); }},
      {"GENERAL_POSITIONING", [](Harness& h) { h.ToGeneralPositioning(); }},
      {"OBSTACLE_AVOIDANCE", [](Harness& h) { h.ToObstacleAvoidance(); }},
      {"POSE_STABILIZATION", [](Harness& h) { h.ToPoseStabilization(); }},
      {"STOPPED", [](Harness& h) { h.ToStopped(); }},
      {"FAULT", [](Harness& h) { h.ToFault(); }},
      {"DRIVING",
       [](Harness& h) {
         Command c;
         c.kind = CommandKind::kDrive;
         c.drive_v_mps = 0.2;
         c.drive_duration_s = 5;
         h.Send(c);
         h.Steps(10);
         ASSERT_GT(h.out.wheels.v_mps, 0);
       }},
  };
}

TEST(TransitionsTest, UserStopFromEveryState) {
  for (const Reach& r : AllStates()) {
    SCOPED_TRACE(r.name);
    Harness h;
    r.go(h);
    h.Send(CommandKind::kStop);
    const Mode expect = std::string(r.name) == "FAULT" ? Mode::kFault : Mode::kStopped;
    EXPECT_EQ(h.s.mode, expect);
    EXPECT_EQ(h.s.phase, Phase::kNone);
    EXPECT_EQ(h.out.wheels.v_mps, 0);
    EXPECT_EQ(h.out.wheels.w_radps, 0);
    EXPECT_FALSE(h.s.has_goal);
    h.Steps(5);  // and it stays put
    EXPECT_EQ(h.s.mode, expect);
    EXPECT_EQ(h.out.wheels.v_mps, 0);
    EXPECT_EQ(h.out.wheels.w_radps, 0);
  }
}

TEST(TransitionsTest, MotorFaultFromEveryStateAndReset) {
  for (const Reach& r : AllStates()) {
    SCOPED_TRACE(r.name);
    Harness h;
    r.go(h);
    const bool had_goal = h.s.has_goal;
    const bool driving_leg = had_goal && h.s.phase != Phase::kPlanning;
    h.in.motor.fault = true;
    h.in.motor.fault_code = 0x7500;
    h.Step();
    EXPECT_EQ(h.s.mode, Mode::kFault);
    EXPECT_EQ(h.s.reason, Reason::kMotorFault);
    EXPECT_EQ(h.out.wheels.v_mps, 0);
    EXPECT_EQ(h.out.wheels.w_radps, 0);
    // Reset is refused while the drive still reports the fault ...
    h.Send(CommandKind::kResetFault);
    EXPECT_EQ(h.s.mode, Mode::kFault);
    // ... and a stop does not hide the fault.
    h.Send(CommandKind::kStop);
    EXPECT_EQ(h.s.mode, Mode::kFault);
    h.in.motor.fault = false;
    h.Send(CommandKind::kResetFault);
    // An interrupted leg resumes on (still trusted) odometry, an interrupted plan relocalizes
    // first (RecoveryTest has the cases); otherwise back to READY.
    EXPECT_EQ(h.s.mode, driving_leg ? Mode::kNavigating
                        : had_goal  ? Mode::kLocalizing
                                    : Mode::kReady);
  }
}

TEST(TransitionsTest, CommandsAcceptedOnlyWhereTheyMakeSense) {
  struct Case {
    const char* state;
    CommandKind cmd;
    bool accepted;
  };
  const std::vector<Case> cases = {
      {"READY", CommandKind::kAddNode, false},
      {"READY", CommandKind::kStopMapping, false},
      {"MAPPING", CommandKind::kLocalize, false},
      {"MAPPING", CommandKind::kGoto, false},
      {"MAPPING", CommandKind::kStartMapping, false},
      {"LOCALIZING", CommandKind::kGoto, false},
      {"PLANNING", CommandKind::kStartMapping, false},
      {"GENERAL_POSITIONING", CommandKind::kLocalize, false},
      {"GENERAL_POSITIONING", CommandKind::kDrive, false},
      {"STOPPED", CommandKind::kLocalize, true},
      {"STOPPED", CommandKind::kStartMapping, true},
      {"READY", CommandKind::kGoto, true},
  };
  const auto states = AllStates();
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(c.state) + " cmd " + std::to_string(static_cast<int>(c.cmd)));
    Harness h;
    for (const Reach& r : states)
      if (std::string(r.name) == c.state) r.go(h);
    const Mode before = h.s.mode;
    const Phase phase_before = h.s.phase;
    h.ClearEffects();
    Command cmd;
    cmd.kind = c.cmd;
    cmd.node = 2;
    cmd.drive_duration_s = 1;
    h.Send(cmd);
    const bool rejected = h.LastEvent(Event::kCommandRejected) != nullptr;
    EXPECT_EQ(!rejected, c.accepted);
    if (rejected) {
      EXPECT_EQ(h.s.mode, before);
      EXPECT_EQ(h.s.phase, phase_before);
    }
  }
}

TEST(TransitionsTest, TeleopDriveEndsAfterItsTimeOrOnAnyCommand) {
  Harness h;
  Command c;
  c.kind = CommandKind::kDrive;
  c.drive_v_mps = 0.2;
  c.drive_w_radps = 0.1;
  c.drive_duration_s = 1.0;
  h.Send(c);
  h.Steps(30);  // accelerates at max_accel: 0.2 m/s after 0.25 s
  EXPECT_NEAR(h.out.wheels.v_mps, 0.2, 1e-9);
  EXPECT_NEAR(h.out.wheels.w_radps, 0.1, 1e-9);
  h.Steps(30);  // 1.2 s in total
  EXPECT_EQ(h.out.wheels.v_mps, 0);
  EXPECT_FALSE(h.s.drive_active);

  h.Send(c);
  h.Steps(10);
  EXPECT_GT(h.out.wheels.v_mps, 0);
  h.Send(CommandKind::kLocalize);  // any other command stops the drive
  EXPECT_EQ(h.out.wheels.v_mps, 0);

  Harness bad;
  c.drive_duration_s = 1e6;  // beyond drive_max_duration_s
  bad.Send(c);
  EXPECT_NE(bad.LastEvent(Event::kCommandRejected), nullptr);
  EXPECT_FALSE(bad.s.drive_active);
}

TEST(TransitionsTest, AccelerationLimitedStopImmediate) {
  Harness h;
  Command c;
  c.kind = CommandKind::kDrive;
  c.drive_v_mps = 0.4;
  c.drive_duration_s = 5.0;
  h.Send(c);
  EXPECT_EQ(h.out.wheels.v_mps, 0.0);  // first step of a fresh machine: dt = 0
  h.Step();
  EXPECT_NEAR(h.out.wheels.v_mps, h.p.max_accel_mps2 * Harness::kDt, 1e-9);
  h.Steps(50);
  EXPECT_NEAR(h.out.wheels.v_mps, 0.4, 1e-9);
  h.Send(CommandKind::kStop);
  EXPECT_EQ(h.out.wheels.v_mps, 0.0);
}

TEST(TransitionsTest, StaleOdometryOrMotorHoldsTheWheels) {
  struct Case {
    const char* name;
    std::function<void(Harness&)> spoil;
    Reason hold;
  };
  const std::vector<Case> cases = {
      {"odometry_stale", [](Harness& h) { h.freeze_odom = true; }, Reason::kOdometryStale},
      {"odometry_invalid", [](Harness& h) { h.in.odom.valid = false; }, Reason::kOdometryStale},
      {"motor_status_stale", [](Harness& h) { h.freeze_motor = true; }, Reason::kMotorStatusStale},
      {"motor_not_operational", [](Harness& h) { h.in.motor.operational = false; },
       Reason::kMotorNotReady},
  };
  for (const Case& c : cases) {
    for (const char* where : {"drive", "gp"}) {
      SCOPED_TRACE(std::string(c.name) + " in " + where);
      Harness h;
      if (std::string(where) == "gp") {
        h.ToGeneralPositioning();
        h.Steps(20);
      } else {
        Command d;
        d.kind = CommandKind::kDrive;
        d.drive_v_mps = 0.3;
        d.drive_duration_s = 20;
        h.Send(d);
        h.Steps(20);
      }
      ASSERT_GT(h.out.wheels.v_mps, 0);
      c.spoil(h);
      h.Steps(15);  // 0.3 s: beyond every freshness timeout
      EXPECT_EQ(h.out.wheels.v_mps, 0);
      EXPECT_EQ(h.out.wheels.w_radps, 0);
      EXPECT_EQ(h.s.hold, c.hold);
      const Phase phase = h.s.phase;
      h.Steps(100);  // held, not failed: the phase waits
      EXPECT_EQ(h.s.phase, phase);
      // Fresh again: moving again.
      h.freeze_odom = h.freeze_motor = false;
      h.in.odom.valid = h.in.motor.operational = true;
      h.Steps(20);
      EXPECT_GT(h.out.wheels.v_mps, 0);
      EXPECT_EQ(h.s.hold, Reason::kNone);
    }
  }
}

TEST(TransitionsTest, ParamsValidate) {
  Params p;
  EXPECT_TRUE(p.Validate().ok()) << p.Validate().message();
  p.homing_done_exit_error = p.homing_done_enter_error;  // no hysteresis band
  EXPECT_FALSE(p.Validate().ok());
  EXPECT_NE(p.Validate().message().find("homing_done_exit_error"), std::string::npos);
  p = Params{};
  p.eq4_k_alpha = 0.5;  // must be negative
  EXPECT_FALSE(p.Validate().ok());
  p = Params{};
  p.max_speed_mps = std::nan("");
  EXPECT_FALSE(p.Validate().ok());
}

}  // namespace
}  // namespace omninav::sm

namespace omninav::sm {
namespace {

TEST(TransitionsTest, FaultResetResumesTheInterruptedGoal) {
  testing::Harness h;
  h.p.odometry_trust_distance_m = 0;  // not on odometry (RecoveryTest): relocalize and replan
  h.ToGeneralPositioning();
  h.in.motor.fault = true;
  h.Step();
  ASSERT_EQ(h.s.mode, Mode::kFault);
  h.in.motor.fault = false;
  h.ClearEffects();
  h.Send(CommandKind::kResetFault);
  EXPECT_EQ(h.s.mode, Mode::kLocalizing);
  EXPECT_TRUE(h.s.has_goal);
  EXPECT_EQ(h.s.goal_node, 2u);
  h.in.localization.request_id = h.LastId(EffectKind::kLocalize);
  h.in.localization.accepted = true;
  h.in.localization.node = 1;
  h.Step();
  EXPECT_EQ(h.s.phase, Phase::kPlanning);
  EXPECT_EQ(h.Get(EffectKind::kPlanRoute).other_node, 2u);

  testing::Harness off;
  off.p.resume_goal_after_fault = false;
  off.ToGeneralPositioning();
  off.ToFault();
  off.in.motor.fault = false;
  off.Send(CommandKind::kResetFault);
  EXPECT_EQ(off.s.mode, Mode::kReady);
  EXPECT_FALSE(off.s.has_goal);
}

TEST(TransitionsTest, FailedRelocalizationOnAMissionAsksAgain) {
  testing::Harness h;
  h.p.relocalize_max_attempts = 2;
  Command c;
  c.kind = CommandKind::kGoto;
  c.node = 5;
  h.Send(c);  // not localized yet: LOCALIZING with the goal
  const int delay_steps = static_cast<int>(h.p.relocalize_retry_delay_s / testing::Harness::kDt);
  for (int attempt = 0; attempt < 3; ++attempt) {
    ASSERT_EQ(h.s.mode, Mode::kLocalizing) << attempt;
    const uint32_t asked = h.LastId(EffectKind::kLocalize);
    h.in.localization.request_id = asked;
    h.in.localization.accepted = false;
    h.Step();
    if (attempt == 2) break;
    // Asked again on a later view, not on the panorama that just failed.
    h.Steps(delay_steps - 2);
    EXPECT_EQ(h.LastId(EffectKind::kLocalize), asked) << attempt;
    h.Steps(3);
    EXPECT_NE(h.LastId(EffectKind::kLocalize), asked) << attempt;
  }
  EXPECT_EQ(h.s.mode, Mode::kReady);
  EXPECT_EQ(h.s.reason, Reason::kLocalizationFailed);
  EXPECT_FALSE(h.s.has_goal);
}

}  // namespace
}  // namespace omninav::sm
