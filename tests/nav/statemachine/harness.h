// Test harness for the navigation state machine: holds State/Inputs/Params, advances a simulated
// time line in fixed steps, keeps the input stamps fresh unless a test freezes them, and drives
// the machine into each mode and phase through its public commands (no poking at internals).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "nav/statemachine/step.h"

namespace omninav::sm::testing {

class Harness {
 public:
  static constexpr double kDt = 0.02;  // 50 Hz control loop

  Harness() {
    in.odom.valid = true;
    in.motor.valid = true;
    in.motor.operational = true;
    in.obstacles.valid = true;
    in.visual.valid = true;
    in.visual.node = kNoNode;
    // Every step is a new camera frame here, and the phase tests set the error frame by frame:
    // they see the settle logic on each frame's error. Averaging over frames (the product's
    // default) has its own tests, which set this back.
    p.homing_done_average_frames = 1;
  }

  State s;
  Inputs in;
  Params p;
  Timestamp now{FromSeconds(100.0)};
  StepOutput out;
  std::vector<Effect> effects;                   // every effect since the last ClearEffects()
  void (*around_step)(bool entering) = nullptr;  // hook around sm::Step (allocation counting)
  bool freeze_odom = false, freeze_motor = false, freeze_grid = false, freeze_visual = false;

  const StepOutput& Step(double dt = kDt) {
    now += FromSeconds(dt);
    if (!freeze_odom) in.odom.stamp = now;
    if (!freeze_motor) in.motor.stamp = now;
    if (!freeze_grid) in.obstacles.stamp = now;
    if (!freeze_visual) in.visual.stamp = now;
    if (around_step) around_step(true);
    out = sm::Step(s, in, now, p);
    if (around_step) around_step(false);
    s = out.state;
    for (const Effect& e : out.effects) effects.push_back(e);
    in.command = Command{};  // a command is consumed by one step
    return out;
  }
  void Steps(int n) {
    for (int i = 0; i < n; ++i) Step();
  }
  const StepOutput& Send(const Command& c) {
    in.command = c;
    return Step();
  }
  const StepOutput& Send(CommandKind k) {
    Command c;
    c.kind = k;
    return Send(c);
  }
  void ClearEffects() { effects.clear(); }
  // The newest effect of a kind, or nullptr.
  const Effect* Last(EffectKind k) const {
    for (auto it = effects.rbegin(); it != effects.rend(); ++it)
      if (it->kind == k) return &*it;
    return nullptr;
  }
  // A copy of the newest effect of a kind (a default one, and a test failure, if none).
  Effect Get(EffectKind k) const {
    const Effect* e = Last(k);
    if (e == nullptr) {
      ADD_FAILURE() << "no effect of kind " << static_cast<int>(k);
      return Effect{};
    }
    return *e;
  }
  // The request id of the newest effect of a kind (0, and a test failure, if there is none).
  uint32_t LastId(EffectKind k) const {
    const Effect* e = Last(k);
    if (e == nullptr) {
      ADD_FAILURE() << "no effect of kind " << static_cast<int>(k);
      return 0;
    }
    return e->request_id;
  }
  const Effect* LastEvent(Event ev) const {
    for (auto it = effects.rbegin(); it != effects.rend(); ++it)
      if (it->kind == EffectKind::kLogEvent && it->event == ev) return &*it;
    return nullptr;
  }

  // --- reaching each mode / phase through commands -------------------------------------
  // Localized at node 1 at map (0, 0) facing map heading `heading`.
  void ToReadyLocalized(double heading = 0.0) {
    Send(CommandKind::kLocalize);
    ASSERT_EQ(s.mode, Mode::kLocalizing);
    const Effect* e = Last(EffectKind::kLocalize);
    ASSERT_NE(e, nullptr);
    in.localization.request_id = e->request_id;
    in.localization.accepted = true;
    in.localization.node = 1;
    in.localization.node_pose = Pose2{0, 0, 0};
    in.localization.rotation_valid = true;
    in.localization.rotation_rad = static_cast<float>(heading);
    Step();
    ASSERT_EQ(s.mode, Mode::kReady);
    ASSERT_EQ(s.current_node, 1u);
  }
  void ToPlanning(uint32_t goal = 2) {
    ToReadyLocalized(in.odom.pose.theta_rad);
    Command c;
    c.kind = CommandKind::kGoto;
    c.node = goal;
    Send(c);
    ASSERT_EQ(s.mode, Mode::kNavigating);
    ASSERT_EQ(s.phase, Phase::kPlanning);
  }
  // One leg from node 1 at (0, 0) to node 2 at `target` (with its heading).
  Route OneLegRoute(Pose2 target) const {
    Route r;
    const Effect* e = Last(EffectKind::kPlanRoute);
    r.request_id = e ? e->request_id : 0;
    r.found = true;
    r.start_node = 1;
    r.start_pose = Pose2{0, 0, 0};
    r.num_legs = 1;
    r.legs[0].to_node = 2;
    r.legs[0].target = target;
    r.legs[0].has_target_heading = true;
    return r;
  }
  void SendRoute(const Route& r) {
    Command c;
    c.kind = CommandKind::kRoute;
    c.route = r;
    Send(c);
  }
  // ALIGNMENT toward node 2 at (2, 0) while the robot faces +1 rad.
  void ToAlignment() {
    p.stabilize_at_start = false;
    in.odom.pose = Pose2{0, 0, 1.0};
    ToPlanning();
    SendRoute(OneLegRoute(Pose2{2, 0, 0}));
    ASSERT_EQ(s.phase, Phase::kAlignment);
  }
  void ToGeneralPositioning() {
    ToAlignment();
    in.odom.pose.theta_rad = 0.0;
    for (int i = 0; i < p.align_hold_cycles; ++i) Step();
    ASSERT_EQ(s.phase, Phase::kGeneralPositioning);
  }
  // A two-leg route: node 2 at (2, 0) passed through (no heading), then node 3 at (2, 2).
  void ToGeneralPositioningOnTwoLegs() {
    p.stabilize_at_start = false;
    ToPlanning(3);
    Route r = OneLegRoute(Pose2{2, 0, 0});
    r.num_legs = 2;
    r.legs[0].has_target_heading = false;
    r.legs[1].to_node = 3;
    r.legs[1].target = Pose2{2, 2, M_PI / 2};
    SendRoute(r);
    Steps(p.align_hold_cycles);
    ASSERT_EQ(s.phase, Phase::kGeneralPositioning);
  }
  // A wall across the path `ahead_m` in front of the robot (odometry frame, robot at origin).
  void PutWallAhead(double ahead_m) {
    auto& g = in.obstacles;
    g.origin_x_m = -2.0f;
    g.origin_y_m = -2.0f;
    const int ix = static_cast<int>((ahead_m - g.origin_x_m) / g.cell_m);
    for (int iy = 20; iy < 60; ++iy) g.set(ix, iy, true);
    g.occupied_count = 40;
  }
  void ClearGrid() {
    in.obstacles.bits.fill(0);
    in.obstacles.moving_bits.fill(0);
    in.obstacles.occupied_count = 0;
  }
  void ToObstacleAvoidance() {
    ToGeneralPositioning();
    PutWallAhead(0.6);
    WaitForObstacleAvoidance();
  }
  // Blocked in GENERAL_POSITIONING: it stands and looks for Params::avoid_wait_s, then goes round.
  void WaitForObstacleAvoidance() {
    for (int i = 0; i <= static_cast<int>(p.avoid_wait_s / kDt) + 1; ++i) {
      Step();
      if (s.phase == Phase::kObstacleAvoidance) break;
    }
    ASSERT_EQ(s.phase, Phase::kObstacleAvoidance);
  }
  // The node seen with `error` (the home vector's norm, as the vision thread reports it) and a
  // home vector toward (ux, uy), scaled to that norm; straight ahead when no direction is given.
  void SeeNode(uint32_t node, int matches, double error, double ux = 0, double uy = 0) {
    in.visual.node = node;
    in.visual.positive_matches = matches;
    in.visual.match_ratio = 0.6f;
    in.visual.homing_error = static_cast<float>(error);
    const double n = std::hypot(ux, uy);
    const double dx = n > 0 ? ux / n : 1.0, dy = n > 0 ? uy / n : 0.0;
    in.visual.home_vx = static_cast<float>(error * dx);
    in.visual.home_vy = static_cast<float>(error * dy);
  }
  void ToPoseStabilization() {
    ToGeneralPositioning();
    in.odom.pose = Pose2{1.9, 0.0, 0.0};
    SeeNode(2, 80, 0.5, 0.1, 0.0);
    Step();
    ASSERT_EQ(s.phase, Phase::kPoseStabilization);
  }
  // Homing settled on node 2 (its route leg has a heading): final alignment, with the view's
  // rotation valid (the caller sets it).
  void ToFinalAlignment() {
    ToPoseStabilization();
    SeeNode(2, 80, 0.0);
    Steps(p.homing_done_hold_cycles);
    ASSERT_TRUE(s.final_align);
    in.visual.rotation_valid = true;
  }
  void ToMapping() {
    Send(CommandKind::kStartMapping);
    ASSERT_EQ(s.mode, Mode::kMapping);
  }
  void ToStopped() {
    Send(CommandKind::kStop);
    ASSERT_EQ(s.mode, Mode::kStopped);
  }
  void ToFault() {
    in.motor.fault = true;
    Step();
    ASSERT_EQ(s.mode, Mode::kFault);
  }
};

}  // namespace omninav::sm::testing
