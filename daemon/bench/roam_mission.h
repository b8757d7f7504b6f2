// RoamMission: teach-and-roam on a RoamRobot with the real navigation state machine
// (nav/statemachine Step at 50 Hz), real matching and homing (nav/vision, nav/homing: ratio +
// cross check, rotation-consensus outlier rejection, Eq. 2 IBVS home vector, Eq. 3 waypoint
// score), SQLite node storage (storage/MapStore) and Dijkstra over the taught graph.
//
// It plays the parts of the daemon's threads in one loop: the CAN thread (RoamRobot::Tick), the
// control thread (Step), the vision thread (a panorama every camera period, matched against the
// node the state machine targets), the obstacle thread (a stereo frame every stereo period),
// the storage thread (kStoreNode -> MapStore::AddNode -> kNodeStored), the planner (kPlanRoute)
// and localization (kLocalize). A supervisor, like an integrator's script, resets faults once the
// drives are healthy and re-issues the goal.
//
// Teaching is what an operator does with `omninav drive` + `omninav node add`: the robot is
// teleoperated (kDrive, steered from the true pose, the operator's eyes) along the world's route;
// at each route point a node is added, unless a node already exists within dedupe_radius_m of it
// (a revisit: the robot is driven onto that node and the mapping continues from it, adding an
// edge). Each node is validated by the Eq. 3 score of its matches with the view 0.3 m further on.
//
// Thread-safety: one thread.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "daemon/bench/roam_robot.h"
#include "nav/statemachine/step.h"
#include "storage/map_store.h"

namespace omninav::roam {

enum class Lighting { kDay, kNight, kCycle };

struct MissionOptions {
  int targets = 20;
  uint64_t seed = 1;
  Lighting lighting = Lighting::kCycle;
  double light_period_s = 60.0;  // kCycle: day and night swap this often (sim time)
  double plateau_after_s = 20;   // sm::Params::homing_plateau_after_s (0: off, see MissionParams)
  double side_limit_speed_mps = sm::Params{}.side_limit_speed_mps;  // 0: off (Params)
  double side_limit_hold_s = sm::Params{}.side_limit_hold_s;        // 0: no hold (Params)
  double target_timeout_s = 240.0;
  double dedupe_radius_m = 0.3;
  double reach_tolerance_m = 0.10;  // "reached": true pose this close to the taught pose
  int max_nodes = -1;               // teach only the first N route points (-1: all)
  std::string db_path;              // SQLite map file ("" : a temporary file)
};

struct TaughtNode {
  uint32_t id = 0;  // MapStore id
  std::string name;
  sm::Pose2 map_pose;     // as the state machine stored it (map frame = teaching odometry)
  sim::Pose2D true_pose;  // ground truth at teaching time
  FeatureSet features;
  double score = 0;
  bool score_ok = false;
  bool scored = false;
  int score_matches = 0;
};

struct TargetResult {
  int index = 0;
  uint32_t node = 0;
  bool reached = false;        // goal_reached and within reach_tolerance_m
  bool goal_reported = false;  // the state machine said goal_reached
  double error_cm = 0, heading_err_deg = 0;
  double start_s = 0, end_s = 0;
  std::string light;
  std::string outcome;  // "reached", "off_by_<cm>", "timeout", "relocalize_exhausted", ...
  int relocalizations = 0;
};

struct PhaseSample {
  double t_s;
  std::string phase;  // mode or NAVIGATING/<phase>
};

struct TrajPoint {
  double t_s;
  double x, y;
  int target;  // -1 while teaching
};

class RoamMission {
 public:
  static Result<std::unique_ptr<RoamMission>> Create(std::unique_ptr<RoamRobot> robot,
                                                     const MissionOptions& options);
  ~RoamMission();

  // Brings the drives up and teaches the route. Prints one line per node when `log` is set.
  Status Teach();
  // Drives to one random target (or `node` if given); returns its result.
  TargetResult RunTarget(std::optional<uint32_t> node = std::nullopt);
  // Ends the running RunTarget() at the next cycle (from on_tick).
  void AbortTarget() { abort_target_ = true; }
  // Runs the simulation for `seconds` without a new goal (fault tests: let things settle).
  void RunFor(double seconds);
  // The daemon restarted after kill -9: a new CiA 402 master, a fresh state machine (the robot's
  // node is unknown: the next goto localizes first), nodes and edges reloaded from the map file.
  Status RestartDaemon();
  // Sends a command to the state machine at the next control step.
  void Send(const sm::Command& c);

  // Hook run after every 1 ms tick (fault injection at a chosen moment).
  std::function<void(RoamMission&)> on_tick;
  std::function<void(const std::string&)> log;  // progress lines
  bool verbose = false;                         // also log every mode/phase change
  // ... and every POSE_STABILIZATION frame: true pose, homing error and vector (robot frame),
  // positive matches, the settle latch, refinement time and final alignment. What found that
  // one low frame latched a settle 6.9 cm short (session 13).
  bool trace_homing = false;
  // ... and every control cycle between these simulated times: command, hold reason, true pose,
  // the grid's free distance along the commanded arc and its nearest cell within +-1 rad, and
  // the people within 1.5 m (bearing in the robot frame). What showed why contacts happened
  // (session 15: a walker unseen beside the head's view; a door jamb forgotten by the grid).
  double trace_motion_from_s = 0, trace_motion_to_s = 0;
  // Wall and process CPU time spent per part (profiling the lockstep loop): vision, stereo, CAN
  // ticks, step. On the shared machine the CPU split is the meaningful one.
  double wall_vision_s = 0, wall_stereo_s = 0, wall_can_s = 0, wall_step_s = 0;
  double cpu_vision_s = 0, cpu_stereo_s = 0, cpu_can_s = 0, cpu_step_s = 0;
  // Simulated seconds the speed limit beside the robot held it (sm::StepOutput::side_limited).
  double side_limited_s = 0;

  RoamRobot& robot() { return *robot_; }
  const std::vector<TaughtNode>& nodes() const { return nodes_; }
  const std::vector<TargetResult>& results() const { return results_; }
  const std::vector<PhaseSample>& phases() const { return phases_; }
  const std::vector<TrajPoint>& trajectory() const { return traj_; }
  const std::vector<std::pair<uint32_t, uint32_t>>& edges() const { return edges_; }
  const sm::State& state() const { return state_; }
  const sm::StepOutput& last_output() const { return out_; }
  storage::MapStore& store() { return *store_; }
  const std::string& db_path() const { return db_path_; }
  int store_failures() const { return store_failures_; }
  // Node features refreshed from the store (the nodes the robot relies on are on disk).
  const TaughtNode* node(uint32_t id) const;

 private:
  RoamMission(std::unique_ptr<RoamRobot> robot, const MissionOptions& options);
  // One 20 ms control cycle: inputs -> Step -> effects -> wheels, then 20 CAN ticks.
  void Cycle();
  void HandleEffect(const sm::Effect& e);
  void StoreNode(const sm::Effect& e);
  sm::LocalizationInput Localize(uint32_t request_id);
  void Vision();
  void TraceMotion();  // one line a cycle inside the trace window (trace_motion_*)
  void UpdateLight();
  void Teleop(double v, double w);
  bool DriveTo(double x, double y, double tol_m, double timeout_s);
  bool TurnTo(double heading, double timeout_s);
  void RecordPhase();

  std::unique_ptr<RoamRobot> robot_;
  MissionOptions opt_;
  std::optional<storage::MapStore> store_;
  std::string db_path_;
  bool own_db_ = false;
  sm::Params params_;
  sm::State state_;
  sm::Inputs in_;
  sm::StepOutput out_;
  std::vector<sm::Command> pending_;
  uint32_t next_command_id_ = 1;
  std::vector<TaughtNode> nodes_;
  std::vector<std::pair<uint32_t, uint32_t>> edges_;
  std::vector<TargetResult> results_;
  std::vector<PhaseSample> phases_;
  std::vector<TrajPoint> traj_;
  std::vector<sm::Effect> recent_events_;
  double next_camera_s_ = 0, next_stereo_s_ = 0, next_traj_s_ = 0;
  int current_target_ = -1;
  uint64_t rng_state_;
  int store_failures_ = 0;
  size_t contacts_logged_ = 0;
  bool abort_target_ = false;
  // Teaching: the node waiting for its validation view.
  int score_pending_ = -1;
  sm::Pose2 score_from_;
};

}  // namespace omninav::roam
