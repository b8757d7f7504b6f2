#include "daemon/bench/roam_mission.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <limits>
#include <optional>

#include "daemon/services/localize.h"
#include "daemon/services/node_storage.h"
#include "daemon/services/observation.h"
#include "daemon/services/route_planner.h"
#include "nav/obstacle/path_queries.h"

namespace omninav::roam {
namespace {

constexpr double kCycleS = 0.02;  // control period (50 Hz)
constexpr int kTicksPerCycle = 20;

double Wrap(double a) {
  return obstacle::WrapAngle(a);
}

uint64_t SplitMix(uint64_t& s) {
  uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Adds the wall and CPU time of its scope to two counters. CPU is the whole process's
// (CLOCK_PROCESS_CPUTIME_ID): the loop is single-threaded, but OpenCV runs parts of SIFT on its
// worker threads inside the call, and on the shared machine wall time mostly measures the
// other jobs.
class PartTimer {
 public:
  PartTimer(double* wall_s, double* cpu_s)
      : wall_s_(wall_s), cpu_s_(cpu_s), wall0_(std::chrono::steady_clock::now()), cpu0_(Cpu()) {}
  ~PartTimer() {
    *wall_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
    *cpu_s_ += Cpu() - cpu0_;
  }
  PartTimer(const PartTimer&) = delete;
  PartTimer& operator=(const PartTimer&) = delete;

 private:
  static double Cpu() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  }
  double* wall_s_;
  double* cpu_s_;
  std::chrono::steady_clock::time_point wall0_;
  double cpu0_;
};

using services::Observation;
using services::Observe;

// "MODE" or "NAVIGATING/PHASE", as the phase plot and the log print it.
std::string PhaseLabel(const sm::State& s) {
  std::string p = sm::ModeName(s.mode);
  if (s.mode == sm::Mode::kNavigating) p += std::string("/") + sm::PhaseName(s.phase);
  return p;
}

sm::Params MissionParams() {
  sm::Params p;
  // homing_error is the IBVS displacement estimate (m, at the assumed 2 m range), see Vision().
  p.homing_done_enter_error = 0.02;
  p.homing_done_exit_error = 0.05;
  // Settled at once only below 0.01, below 0.02 after 4 s more homing (Params). As the only
  // threshold, 0.012 made seeds 3 and 6 reach 6/10 each in session 10 (poor nodes whose error
  // stays above it); bounded in time, it cannot hold the robot there.
  p.homing_done_refine_error = 0.01;
  p.homing_speed_gain = 0.6;
  p.homing_max_speed_mps = 0.15;
  // Eq. 4 at this gain drives 9 mm/s at the enter threshold: the refinement's 4 s covered too
  // little of the last centimetres (Params::homing_min_speed_mps).
  p.homing_min_speed_mps = 0.02;
  // The product's floor (etc/omninav.toml) and localization's acceptance floor. It was 20 here:
  // the apartment's bare bedroom node validates with 13 matches at its own place, so homing
  // onto it counted as lost even on arrival (seed 3: settled 2.6 cm off it with 19 matches, then
  // relocalize_exhausted). Seeds 1-4 and 6, 10 targets: 48 of 50 reached, against 47 with 20.
  p.homing_min_matches = 12;
  // The bare bedroom node 15 at night: 8-10 matches with the robot on it (Params).
  p.homing_weak_view_min_matches = 6;
  // The plateau settle (Params::homing_plateau_after_s) is MissionOptions::plateau_after_s,
  // set in the constructor: 20 s (--plateau-after S; 0: off), at nodes below the 40-match floor
  // only (the Params default). At every node (session 20) it reached the bare bedroom node 15's
  // three timeouts of apartment seed 1, but a plateau settle stopped 13.4 cm off node 6 (97
  // matches, an error small for its displacement) and seed 2 went from 200/200 to 195/200.
  // Restricted to the weak nodes (13, 14, 15 here), both seeds reached 200/200 (session 21).
  p.final_heading_tolerance_rad = 0.02;
  return p;
}

}  // namespace

RoamMission::RoamMission(std::unique_ptr<RoamRobot> robot, const MissionOptions& options)
    : robot_(std::move(robot)), opt_(options), params_(MissionParams()) {
  params_.homing_plateau_after_s = options.plateau_after_s;
  params_.side_limit_speed_mps = options.side_limit_speed_mps;
  params_.side_limit_hold_s = options.side_limit_hold_s;
  rng_state_ = options.seed * 0x2545F4914F6CDD1Dull + 17;
}

RoamMission::~RoamMission() {
  store_.reset();
  if (own_db_) {
    std::error_code ec;
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db_path_ + suffix, ec);
  }
}

Result<std::unique_ptr<RoamMission>> RoamMission::Create(std::unique_ptr<RoamRobot> robot,
                                                         const MissionOptions& options) {
  if (options.targets < 0) return Status::Invalid("roam: --targets must be >= 0");
  std::unique_ptr<RoamMission> m(new RoamMission(std::move(robot), options));
  if (Status s = m->params_.Validate(); !s.ok()) return s;
  m->db_path_ = options.db_path;
  if (m->db_path_.empty()) {
    m->db_path_ = (std::filesystem::temp_directory_path() /
                   ("omninav-roam-" + std::to_string(getpid()) + "-" +
                    std::to_string(reinterpret_cast<uintptr_t>(m.get())) + ".db"))
                      .string();
    m->own_db_ = true;
  }
  storage::MapStoreOptions so;
  so.create_if_missing = true;
  auto store = storage::MapStore::Open(m->db_path_, so);
  if (!store.ok()) return store.status();
  m->store_.emplace(std::move(*store));
  m->in_.visual.node = sm::kNoNode;
  return m;
}

const TaughtNode* RoamMission::node(uint32_t id) const {
  for (const TaughtNode& n : nodes_)
    if (n.id == id) return &n;
  return nullptr;
}

void RoamMission::Send(const sm::Command& c) {
  pending_.push_back(c);
  pending_.back().id = next_command_id_++;
}

void RoamMission::UpdateLight() {
  std::string want = "day";
  if (opt_.lighting == Lighting::kNight) {
    want = "night";
  } else if (opt_.lighting == Lighting::kCycle && current_target_ >= 0) {
    const long k = static_cast<long>(std::floor(robot_->sim_seconds() / opt_.light_period_s));
    want = (k % 2 == 1) ? "night" : "day";
  }
  if (robot_->world().lights.count(want) == 0) want = "day";
  robot_->set_light(want);
}

void RoamMission::RecordPhase() {
  const std::string p = PhaseLabel(state_);
  if (phases_.empty() || phases_.back().phase != p) {
    phases_.push_back({robot_->sim_seconds(), p});
    if (verbose && log) {
      const auto tp = robot_->true_pose();
      // The map pose the state machine believes next to the true one: where they part is
      // where odometry or a pin went wrong.
      const sm::Pose2 mp = sm::MapPose(state_, in_.odom.pose);
      char line[260];
      std::snprintf(
          line, sizeof line,
          "    %8.2f s  %-32s %-20s true (%.2f, %.2f, %.0f deg) map (%.2f, %.2f, %.0f deg) "
          "matches %d err %.3f",
          robot_->sim_seconds(), p.c_str(), sm::ReasonName(state_.reason), tp.x_m, tp.y_m,
          tp.heading_rad * 180 / M_PI, mp.x_m, mp.y_m, mp.theta_rad * 180 / M_PI,
          in_.visual.positive_matches, double{in_.visual.homing_error});
      log(line);
    }
  }
}

void RoamMission::Vision() {
  // Only frames someone reads are rendered and matched: the state machine's (vision_wanted), or
  // the waypoint score's validation view once the robot is 0.3 m past the new node.
  const uint32_t target = state_.vision_wanted ? state_.vision_target_node : sm::kNoNode;
  const TaughtNode* n = target == sm::kNoNode ? nullptr : node(target);
  const sm::Pose2 od{robot_->odometry().x_m, robot_->odometry().y_m, 0};
  const bool scoring =
      score_pending_ >= 0 && std::hypot(od.x_m - score_from_.x_m, od.y_m - score_from_.y_m) >= 0.3;
  if (n == nullptr && !scoring) return;
  auto cur = robot_->CaptureFeatures();
  if (!cur.ok()) return;  // a failed frame: the observation goes stale, the machine holds
  if (scoring) {
    {
      TaughtNode& sn = nodes_[static_cast<size_t>(score_pending_)];
      const Observation o = Observe(*cur, sn.features);
      const WaypointScore ws = services::ScoreNode(*store_, sn.id, o).score;
      sn.score = ws.entropy;
      sn.score_ok = ws.acceptable;
      sn.scored = true;
      sn.score_matches = o.positive;
      (void)store_->UpdateNodeScore(sn.id, ws.entropy,
                                    std::vector<float>(ws.histogram.begin(), ws.histogram.end()));
      if (log) {
        char line[256];
        std::snprintf(line, sizeof line, "  node %-8s score %.2f (threshold %.2f, %d matches)%s",
                      sn.name.c_str(), ws.entropy, ws.threshold, o.positive,
                      ws.acceptable ? "" : "  POOR WAYPOINT: features from too few directions");
        log(line);
      }
      score_pending_ = -1;
    }
  }
  if (n == nullptr) return;
  in_.visual = services::ToVisualInput(Observe(*cur, n->features), target, robot_->now(),
                                       n->scored ? n->score_matches : 0);
  if (trace_homing && log && state_.phase == sm::Phase::kPoseStabilization) {
    const auto tp = robot_->true_pose();
    char line[260];
    std::snprintf(line, sizeof line,
                  "      homing %.2f s  true (%.3f, %.3f, %.0f deg) node %u  err %.4f  u (%.4f, "
                  "%.4f)  matches %d  settled %d  refine %.1f s  final_align %d",
                  robot_->sim_seconds(), tp.x_m, tp.y_m, tp.heading_rad * 180 / M_PI, target,
                  double{in_.visual.homing_error}, double{in_.visual.home_vx},
                  double{in_.visual.home_vy}, in_.visual.positive_matches, state_.settled ? 1 : 0,
                  state_.refine_s, state_.final_align ? 1 : 0);
    log(line);
  }
}

namespace {
std::vector<services::NodeView> Views(const std::vector<TaughtNode>& nodes) {
  std::vector<services::NodeView> v;
  for (const TaughtNode& n : nodes) v.push_back({n.id, n.map_pose, &n.features});
  return v;
}
}  // namespace

sm::LocalizationInput RoamMission::Localize(uint32_t request_id) {
  auto cur = robot_->CaptureFeatures();
  if (!cur.ok()) {
    sm::LocalizationInput li;
    li.request_id = request_id;
    return li;
  }
  return services::LocalizeView(request_id, *cur, Views(nodes_), edges_);
}

void RoamMission::StoreNode(const sm::Effect& e) {
  sm::Command reply;
  reply.kind = sm::CommandKind::kNodeStored;
  reply.request_id = e.request_id;
  cv::Mat pano;
  auto features = robot_->CaptureFeatures(&pano);
  if (features.ok()) {
    const auto id =
        services::StoreNode(*store_, e, {*features, robot_->light(), cv::mean(pano)[0]});
    reply = services::NodeStoredCommand(e.request_id, id);
    if (id.ok()) {
      TaughtNode tn;
      tn.id = *id;
      tn.name = "node-" + std::to_string(*id);
      tn.map_pose = e.pose;
      tn.true_pose = robot_->true_pose();
      tn.features = std::move(*features);
      nodes_.push_back(std::move(tn));
      // The store may have linked the node to nearby ones too (services::StoreNodeOptions).
      if (auto all = store_->ListEdges(); all.ok()) {
        const std::vector<services::EdgeView> before = std::move(edges_);
        edges_.clear();
        for (const storage::EdgeRecord& er : *all) {
          const services::EdgeView ev{static_cast<uint32_t>(er.from_node),
                                      static_cast<uint32_t>(er.to_node)};
          edges_.push_back(ev);
          const bool known = std::find(before.begin(), before.end(), ev) != before.end();
          if (log && !known && !(ev.first == e.node && ev.second == *id))
            log("  edge node-" + std::to_string(ev.first) + " - node-" + std::to_string(ev.second) +
                " added (a nearby node it sees, or one it drove through)");
        }
      } else if (e.node != sm::kNoNode) {
        edges_.push_back({e.node, nodes_.back().id});
      }
      score_pending_ = static_cast<int>(nodes_.size() - 1);
      score_from_ = {robot_->odometry().x_m, robot_->odometry().y_m, 0};
      if (log) {
        char line[200];
        const auto& tp = nodes_.back().true_pose;
        std::snprintf(line, sizeof line, "node %-8s stored at (%.2f, %.2f, %.0f deg), %zu features",
                      nodes_.back().name.c_str(), tp.x_m, tp.y_m, tp.heading_rad * 180 / M_PI,
                      nodes_.back().features.size());
        log(line);
      }
    } else {
      ++store_failures_;
      if (log) log("node store failed: " + id.status().message());
    }
  } else {
    ++store_failures_;
  }
  Send(reply);
}

void RoamMission::HandleEffect(const sm::Effect& e) {
  switch (e.kind) {
    case sm::EffectKind::kStoreNode:
      StoreNode(e);
      break;
    case sm::EffectKind::kLocalize:
      in_.localization = Localize(e.request_id);
      if (verbose && log) {
        const sm::LocalizationInput& li = in_.localization;
        char line[160];
        std::snprintf(line, sizeof line,
                      "    localize: %s node %u, second/best %.2f, %d candidates",
                      li.accepted ? "accepted" : "refused", li.node, double{li.ratio},
                      int{li.num_candidates});
        log(line);
      }
      break;
    case sm::EffectKind::kPlanRoute: {
      sm::Command c;
      c.kind = sm::CommandKind::kRoute;
      c.route = services::AnswerPlanRequest(e, Views(nodes_), edges_);
      if (log && e.node == sm::kNoNode) {
        char line[160];
        std::snprintf(line, sizeof line,
                      "    lost: driving on odometry from map (%.2f, %.2f) to node %u", e.pose.x_m,
                      e.pose.y_m, c.route.start_node);
        log(line);
      }
      Send(c);
      break;
    }
    case sm::EffectKind::kLogEvent:
      if (log && e.event == sm::Event::kWeakViewArrival) {
        char line[96];
        std::snprintf(line, sizeof line, "    weak view: node %u taken as reached on odometry",
                      e.node);
        log(line);
      }
      if (log && e.event == sm::Event::kHomingPlateau) {
        char line[96];
        std::snprintf(line, sizeof line, "    plateau: node %u settled on the mean of many frames",
                      e.node);
        log(line);
      }
      recent_events_.push_back(e);
      break;
  }
}

void RoamMission::Cycle() {
  UpdateLight();
  const double t = robot_->sim_seconds();
  if (t >= next_camera_s_) {
    next_camera_s_ = t + robot_->options().camera_period_s;
    const PartTimer timer(&wall_vision_s, &cpu_vision_s);
    Vision();
  }
  // Stereo only while a navigation phase reads the grid (teleoperation does not).
  if (state_.obstacles_wanted && t >= next_stereo_s_) {
    next_stereo_s_ = t + robot_->options().stereo_period_s;
    const PartTimer timer(&wall_stereo_s, &cpu_stereo_s);
    (void)robot_->CaptureStereo(out_.pan_target_rad);
  }
  std::optional<PartTimer> step_timer(std::in_place, &wall_step_s, &cpu_step_s);
  // Inputs from the "mailboxes".
  const motor::Odometry od = robot_->odometry();
  in_.odom.valid = od.valid;
  in_.odom.pose = {od.x_m, od.y_m, Wrap(od.theta_rad)};
  in_.odom.v_mps = od.v_mps;
  in_.odom.w_radps = od.omega_radps;
  in_.odom.stamp = od.stamp;
  const motor::MotorState ms = robot_->motor_state();
  constexpr uint32_t kNotOperational = motor::stop::kNotRunning | motor::stop::kDriveNotReady |
                                       motor::stop::kNotEnabled | motor::stop::kDriveFault |
                                       motor::stop::kBusOff | motor::stop::kDriveLost;
  constexpr uint32_t kFault =
      motor::stop::kDriveFault | motor::stop::kBusOff | motor::stop::kDriveLost;
  in_.motor.valid = true;
  in_.motor.operational = (ms.stop_reasons & kNotOperational) == 0;
  in_.motor.fault = (ms.stop_reasons & kFault) != 0;
  in_.motor.fault_code = std::max(ms.drives[0].last_emcy_code, ms.drives[1].last_emcy_code);
  in_.motor.stamp = robot_->now();
  in_.obstacles = robot_->obstacles();
  in_.command = sm::Command{};
  if (!pending_.empty()) {
    in_.command = pending_.front();
    pending_.erase(pending_.begin());
  }
  out_ = sm::Step(state_, in_, robot_->now(), params_);
  state_ = out_.state;
  if (out_.side_limited) side_limited_s += kCycleS;
  for (const sm::Effect& e : out_.effects) HandleEffect(e);
  if (in_.localization.request_id != 0 && state_.pending_localize_request == 0)
    in_.localization = sm::LocalizationInput{};
  RecordPhase();
  if (trace_motion_to_s > trace_motion_from_s) TraceMotion();
  robot_->Command(out_.wheels.v_mps, out_.wheels.w_radps);
  step_timer.reset();
  {
    const PartTimer timer(&wall_can_s, &cpu_can_s);
    for (int i = 0; i < kTicksPerCycle; ++i) {
      robot_->Tick();
      if (on_tick) on_tick(*this);
    }
  }
  while (contacts_logged_ < robot_->contacts().size()) {
    const RoamRobot::Contact& c = robot_->contacts()[contacts_logged_++];
    if (!log) continue;
    const std::string p = PhaseLabel(state_);
    char line[420];
    if (!c.person) {
      std::snprintf(line, sizeof line,
                    "  CONTACT with a wall/box at %.2f s, robot at (%.2f, %.2f) %.2f m/s, %s",
                    c.t_s, c.x_m, c.y_m, c.robot_speed_mps, p.c_str());
    } else {
      // The window's shares say who closed the gap (RoamRobot::RobotCaused); the instant rule's
      // verdict is shown when it differs.
      std::snprintf(
          line, sizeof line,
          "  CONTACT with a person at %.2f s, robot at (%.2f, %.2f) %.2f m/s (%.2f m/s toward), "
          "person at %.0f deg closing %.2f m/s (1 s before at %.0f deg; gap closed by robot %.2f "
          "m, person %.2f m), %d grid cells there (%d moving), head at %.0f deg, %s%s%s",
          c.t_s, c.x_m, c.y_m, c.robot_speed_mps, c.toward_mps, c.bearing_rad * 180 / M_PI,
          c.person_toward_mps, c.bearing_before_rad * 180 / M_PI, c.closed.robot_m,
          c.closed.person_m, c.grid_cells, c.moving_cells, c.pan_rad * 180 / M_PI, p.c_str(),
          c.robot_caused ? "" : " (walked into the robot)",
          c.robot_caused == c.robot_caused_instant
              ? ""
              : (c.robot_caused_instant ? " [the instant rule: robot-caused]"
                                        : " [the instant rule: walked into the robot]"));
    }
    log(line);
  }
  if (robot_->sim_seconds() >= next_traj_s_) {
    next_traj_s_ = robot_->sim_seconds() + 0.2;
    const auto p = robot_->true_pose();
    traj_.push_back({robot_->sim_seconds(), p.x_m, p.y_m, current_target_});
  }
}

void RoamMission::TraceMotion() {
  const double t = robot_->sim_seconds();
  if (!log || t < trace_motion_from_s || t > trace_motion_to_s) return;
  const sim::Pose2D tp = robot_->true_pose();
  std::string people;
  for (const sim::PersonState& q : robot_->people()) {
    const double dx = q.position.x - tp.x_m, dy = q.position.y - tp.y_m;
    const double d = std::hypot(dx, dy);
    if (d > 1.5) continue;
    char b[96];
    std::snprintf(b, sizeof b, "  person %d at %.2f m %.0f deg", q.id, d,
                  std::remainder(std::atan2(dy, dx) - tp.heading_rad, 2 * M_PI) * 180 / M_PI);
    people += b;
  }
  const double half = params_.corridor_half_width_m();
  // What the side limit sees (Params::side_limit_*): the nearest moving cell all round and in
  // its sector, and how long ago one was last within its range (the hold).
  const double moving_all =
      obstacle::NearestInSector(in_.obstacles, in_.odom.pose, -M_PI, M_PI,
                                params_.obstacle_lookahead_m, obstacle::CellKind::kMoving);
  const double moving_side = obstacle::NearestInSector(
      in_.obstacles, in_.odom.pose, -params_.side_limit_half_angle_rad,
      params_.side_limit_half_angle_rad, params_.obstacle_lookahead_m, obstacle::CellKind::kMoving);
  const double near_age_s =
      state_.moving_near.count() != 0 ? ToSeconds(robot_->now() - state_.moving_near) : -1;
  char line[640];
  std::snprintf(
      line, sizeof line,
      "      motion %.2f s  %s  v %.3f w %.2f  hold %s  true (%.2f, %.2f, %.0f deg)  free along "
      "the arc %.2f m  nearest ahead %.2f m  side-limited %s moving all round %.2f m, beside "
      "%.2f m, last near %.1f s ago%s",
      t, PhaseLabel(state_).c_str(), out_.wheels.v_mps, out_.wheels.w_radps,
      sm::ReasonName(state_.hold), tp.x_m, tp.y_m, tp.heading_rad * 180 / M_PI,
      obstacle::DistanceAlongArc(in_.obstacles, in_.odom.pose, out_.wheels.v_mps,
                                 out_.wheels.w_radps, half, params_.obstacle_lookahead_m),
      obstacle::NearestInSector(in_.obstacles, in_.odom.pose, -1.0, 1.0,
                                params_.obstacle_lookahead_m),
      out_.side_limited ? "yes" : "no", moving_all, moving_side, near_age_s, people.c_str());
  log(line);
}

void RoamMission::RunFor(double seconds) {
  const double end = robot_->sim_seconds() + seconds;
  while (robot_->sim_seconds() < end) Cycle();
}

void RoamMission::Teleop(double v, double w) {
  // The operator waits while someone is in front of the robot.
  if (v > 0) {
    const auto p = robot_->true_pose();
    for (const sim::PersonState& ps : robot_->people()) {
      const double dx = ps.position.x - p.x_m, dy = ps.position.y - p.y_m;
      const double ahead = dx * std::cos(p.heading_rad) + dy * std::sin(p.heading_rad);
      if (std::hypot(dx, dy) < 1.0 && ahead > 0) v = 0;
    }
  }
  sm::Command c;
  c.kind = sm::CommandKind::kDrive;
  c.drive_v_mps = v;
  c.drive_w_radps = w;
  c.drive_duration_s = 0.1;
  Send(c);
  Cycle();
}

bool RoamMission::TurnTo(double heading, double timeout_s) {
  const double end = robot_->sim_seconds() + timeout_s;
  while (robot_->sim_seconds() < end) {
    const double err = Wrap(heading - robot_->true_pose().heading_rad);
    if (std::fabs(err) < 0.03) break;
    Teleop(0, std::clamp(2.0 * err, -0.8, 0.8));
  }
  for (int i = 0; i < 25; ++i) Teleop(0, 0);
  return std::fabs(Wrap(heading - robot_->true_pose().heading_rad)) < 0.05;
}

bool RoamMission::DriveTo(double x, double y, double tol_m, double timeout_s) {
  const double end = robot_->sim_seconds() + timeout_s;
  {
    const auto p = robot_->true_pose();
    TurnTo(std::atan2(y - p.y_m, x - p.x_m), 20);
  }
  while (robot_->sim_seconds() < end) {
    const auto p = robot_->true_pose();
    const double d = std::hypot(x - p.x_m, y - p.y_m);
    if (d < tol_m) break;
    const double err = Wrap(std::atan2(y - p.y_m, x - p.x_m) - p.heading_rad);
    const double v = std::fabs(err) > 0.6 ? 0.0 : std::min(0.35, 0.8 * d);
    Teleop(v, std::clamp(2.0 * err, -0.8, 0.8));
  }
  for (int i = 0; i < 25; ++i) Teleop(0, 0);
  const auto p = robot_->true_pose();
  return std::hypot(x - p.x_m, y - p.y_m) < tol_m + 0.05;
}

Status RoamMission::Teach() {
  if (!robot_->BringUp()) return Status(EIO, "roam: the simulated drives did not come up");
  RunFor(0.5);
  const auto& route = robot_->world().route;
  if (route.size() < 2) return Status::Invalid("roam: the world has no route (need >= 2 points)");
  size_t count = route.size();
  if (opt_.max_nodes > 0) count = std::min(count, static_cast<size_t>(opt_.max_nodes));
  // The first route point is the start pose: the first node is made by StartMapping.
  sm::Command start;
  start.kind = sm::CommandKind::kStartMapping;
  Send(start);
  RunFor(0.5);
  for (size_t i = 1; i < count; ++i) {
    const sim::Vec2 pt = route[i];
    // A revisit: a node within the dedupe radius is the same place.
    const TaughtNode* same = nullptr;
    for (const TaughtNode& n : nodes_)
      if (std::hypot(n.true_pose.x_m - pt.x, n.true_pose.y_m - pt.y) <= opt_.dedupe_radius_m)
        same = &n;
    const sim::Vec2 goal = same ? sim::Vec2{same->true_pose.x_m, same->true_pose.y_m} : pt;
    if (!DriveTo(goal.x, goal.y, 0.03, 120))
      return Status(EIO, "roam: teleoperation could not reach route point " + std::to_string(i));
    if (same != nullptr) {
      const uint32_t prev = state_.previous_node;
      const uint32_t sid = same->id;
      TurnTo(same->true_pose.heading_rad, 20);
      sm::Command stop;
      stop.kind = sm::CommandKind::kStopMapping;
      Send(stop);
      RunFor(0.1);
      sm::Command again;
      again.kind = sm::CommandKind::kStartMapping;
      again.from_existing = true;
      again.node = sid;
      again.node_pose = same->map_pose;
      Send(again);
      RunFor(0.2);
      storage::EdgeRecord er;
      er.from_node = prev;
      er.to_node = sid;
      if (prev != sid && prev != sm::kNoNode) {
        if (store_->AddEdge(er).ok()) edges_.push_back({prev, sid});
      }
      if (log) log("route point " + std::to_string(i) + " revisits " + same->name + ": edge added");
      continue;
    }
    sm::Command add;
    add.kind = sm::CommandKind::kAddNode;
    Send(add);
    RunFor(0.3);
  }
  // Last node's validation view: 0.35 m back toward the previous point, then onto the node again.
  if (score_pending_ >= 0) {
    const TaughtNode last = nodes_[static_cast<size_t>(score_pending_)];
    const auto p = robot_->true_pose();
    DriveTo(p.x_m - 0.35 * std::cos(p.heading_rad), p.y_m - 0.35 * std::sin(p.heading_rad), 0.03,
            30);
    RunFor(0.5);
    DriveTo(last.true_pose.x_m, last.true_pose.y_m, 0.02, 30);
    TurnTo(last.true_pose.heading_rad, 20);
  }
  sm::Command stop;
  stop.kind = sm::CommandKind::kStopMapping;
  Send(stop);
  RunFor(0.2);
  return Status::Ok();
}

Status RoamMission::RestartDaemon() {
  if (!robot_->RestartMaster()) return Status(EIO, "roam: drives did not come up after restart");
  state_ = sm::State{};
  in_ = sm::Inputs{};
  in_.visual.node = sm::kNoNode;
  pending_.clear();
  score_pending_ = -1;
  store_.reset();
  auto store = storage::MapStore::Open(db_path_);
  if (!store.ok()) return store.status();
  store_.emplace(std::move(*store));
  auto graph = services::LoadGraph(*store_);
  if (!graph.ok()) return graph.status();
  std::vector<TaughtNode> reloaded;
  for (services::LoadedNode& ln : graph->nodes) {
    TaughtNode tn;
    tn.id = ln.id;
    tn.name = ln.name;
    tn.map_pose = ln.map_pose;
    tn.score = ln.score;
    if (const TaughtNode* old = node(tn.id)) {
      tn.true_pose = old->true_pose;  // ground truth is the simulator's, not the map file's
      tn.scored = old->scored;
      tn.score_ok = old->score_ok;
    }
    tn.features = std::move(ln.features);
    reloaded.push_back(std::move(tn));
  }
  edges_ = graph->edges;
  nodes_ = std::move(reloaded);
  RunFor(0.5);
  return Status::Ok();
}

TargetResult RoamMission::RunTarget(std::optional<uint32_t> goal) {
  TargetResult r;
  r.index = static_cast<int>(results_.size());
  current_target_ = r.index;
  if (nodes_.size() < 2) {
    r.outcome = "no_map";
    results_.push_back(r);
    return r;
  }
  if (!goal) {
    uint32_t pick;
    do {
      pick = nodes_[SplitMix(rng_state_) % nodes_.size()].id;
    } while (pick == state_.current_node);
    goal = pick;
  }
  r.node = *goal;
  r.start_s = robot_->sim_seconds();
  UpdateLight();
  r.light = robot_->light();
  sm::Command go;
  go.kind = sm::CommandKind::kGoto;
  go.node = *goal;
  Send(go);
  recent_events_.clear();
  const double end = r.start_s + opt_.target_timeout_s;
  double fault_healthy_s = 0;
  bool reset_sent = false;  // ResetFault sent, the state machine has not left FAULT yet
  double retry_at_s = -1;
  int retries = 0;
  bool done = false;
  abort_target_ = false;
  while (!done && !abort_target_ && robot_->sim_seconds() < end) {
    Cycle();
    for (const sm::Effect& e : recent_events_) {
      if (e.event == sm::Event::kGoalReached && e.node == *goal) {
        r.goal_reported = true;
        done = true;
      } else if (e.event == sm::Event::kHomingFailed) {
        ++r.relocalizations;
      } else if (e.event == sm::Event::kModeChanged && e.mode == sm::Mode::kReady &&
                 e.reason != sm::Reason::kGoalReached && e.reason != sm::Reason::kNone) {
        // Gave up (no route, relocalization exhausted, localization failed): try again a
        // few times after a pause, as an operator would.
        r.outcome = sm::ReasonName(e.reason);
        if (retries < 3 && retry_at_s < 0) retry_at_s = robot_->sim_seconds() + 2.0;
      }
    }
    recent_events_.clear();
    if (retry_at_s >= 0 && robot_->sim_seconds() >= retry_at_s) {
      retry_at_s = -1;
      ++retries;
      Send(go);
    }
    if (retries >= 3 && retry_at_s < 0 && state_.mode == sm::Mode::kReady) break;
    // Supervisor: a fault is reset once the drives are healthy again. The state machine resumes
    // the goal itself (on odometry, or by relocalizing); the goal is re-issued only if the reset
    // left it READY (resume_goal_after_fault off), so a resumed mission sees no rejected goto.
    if (state_.mode == sm::Mode::kFault) {
      const bool healthy = in_.motor.operational && !in_.motor.fault;
      fault_healthy_s = healthy ? fault_healthy_s + kCycleS : 0;
      if (fault_healthy_s >= 0.5) {  // again every 0.5 s while it stays refused
        sm::Command reset;
        reset.kind = sm::CommandKind::kResetFault;
        Send(reset);
        reset_sent = true;
        fault_healthy_s = 0;
      }
    } else if (reset_sent) {
      reset_sent = false;
      if (state_.mode == sm::Mode::kReady) Send(go);
    }
  }
  r.end_s = robot_->sim_seconds();
  const TaughtNode* tn = node(*goal);
  const auto p = robot_->true_pose();
  r.error_cm = 100 * std::hypot(p.x_m - tn->true_pose.x_m, p.y_m - tn->true_pose.y_m);
  r.heading_err_deg = std::fabs(Wrap(p.heading_rad - tn->true_pose.heading_rad)) * 180 / M_PI;
  r.reached = r.goal_reported && r.error_cm <= opt_.reach_tolerance_m * 100;
  if (r.reached) {
    r.outcome = "reached";
  } else if (r.goal_reported) {
    r.outcome = "stopped_off_target";
  } else if (abort_target_) {
    r.outcome = "aborted";
  } else if (r.outcome.empty()) {
    r.outcome = "timeout";
  }
  if (!done) {
    sm::Command stop;
    stop.kind = sm::CommandKind::kStop;
    Send(stop);
    RunFor(0.2);
  }
  results_.push_back(r);
  return r;
}

}  // namespace omninav::roam
