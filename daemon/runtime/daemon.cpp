#include "daemon/runtime/daemon.h"

#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <deque>
#include <map>

#include "daemon/runtime/drive_inputs.h"
#include "daemon/runtime/robot_drive.h"
#include "daemon/runtime/robot_stereo.h"
#include "daemon/runtime/sim_robot.h"
#include "drivers/base/log.h"
#include "drivers/camera/v4l2_camera.h"
#include "nav/map/map_export.h"
#include "nav/map/topo_map.h"

#include <opencv2/imgcodecs.hpp>

namespace omninav {
namespace {
constexpr const char* kLog = "omninavd";
constexpr size_t kQueueCapacity = 256;
using nlohmann::json;
using protocol::Command;
using protocol::ErrorCode;

json SnapshotJson(const StateSnapshot& s, bool simulation, const char* realtime, double rate_hz) {
  json j;
  j["state"] = s.state;
  j["substate"] = s.substate;
  j["pose"] = {{"x_m", s.x_m}, {"y_m", s.y_m}, {"theta_rad", s.theta_rad}, {"valid", s.pose_valid}};
  j["velocity"] = {{"v_mps", s.v_mps}, {"w_radps", s.w_radps}};
  j["node"] = s.current_node;
  j["goal"] = {{"node", s.goal_node}, {"outcome", s.goal_outcome}, {"seq", s.goal_seq}};
  j["matches"] = s.matches;
  j["score"] = s.score;
  if (s.scored_node >= 0) j["score_node"] = {{"node", s.scored_node}, {"good", s.score_ok}};
  j["progress"] = s.progress;
  j["route_edges_left"] = s.route_edges_left;
  j["reason"] = s.fault;
  if (s.truth_valid)
    j["truth"] = {{"x_m", s.truth_x_m},
                  {"y_m", s.truth_y_m},
                  {"theta_rad", s.truth_theta_rad},
                  {"collisions", s.collisions}};
  j["mode"] = simulation ? "simulation" : "robot";
  j["time_s"] = ToSeconds(s.stamp);
  j["control"] = {{"cycle", s.cycle},
                  {"rate_hz", rate_hz},
                  {"realtime", realtime},
                  {"overruns", s.overruns},
                  {"max_overrun_ms", s.max_overrun_ms},
                  {"last_period_ms", s.last_period_ms}};
  return j;
}

json DriveJson(const motor::DriveStatus& d) {
  return {{"node", d.node_id},
          {"link", motor::ToString(d.link)},
          {"nmt", motor::ToString(d.nmt)},
          {"power", motor::ToString(d.power)},
          {"statusword", d.statusword},
          {"target_velocity", d.target_velocity},
          {"position", d.position},
          {"velocity", d.velocity},
          {"last_emcy_code", d.last_emcy_code},
          {"boot_ups", d.boot_ups},
          {"faults", d.faults},
          {"heartbeat_losses", d.heartbeat_losses}};
}

// Robot mode: the CiA 402 master's view of the drives, as the CAN thread last published it.
json DrivesJson(const motor::MotorState& m) {
  const sm::MotorInput in = ToMotorInput(m);
  json j = {{"operational", in.operational},
            {"fault", in.fault},
            {"motion_allowed", m.motion_allowed},
            {"stop_reasons", m.stop_reasons},
            {"bus_off", m.bus_off},
            {"left", DriveJson(m.drives[0])},
            {"right", DriveJson(m.drives[1])},
            {"sync_sent", m.counters.sync_sent},
            {"rpdo_sent", m.counters.rpdo_sent},
            {"frames_received", m.counters.frames_received},
            {"tx_errors", m.counters.tx_errors}};
  if (m.head.present) {
    j["head"] = DriveJson(m.head_drive);
    j["head"]["position_rad"] = m.head.position_rad;
    j["head"]["motion_allowed"] = m.head.motion_allowed;
  }
  return j;
}

}  // namespace

sm::Params ParamsFromConfig(const Config& c) {
  sm::Params p;
  const NavConfig& n = c.nav;
  p.max_speed_mps = n.max_speed_mps;
  p.max_turn_radps = n.max_turn_rate_radps;
  p.align_tolerance_rad = n.align_tolerance_rad;
  p.gp_arrival_bound_m = n.odometry_bound_m;
  p.gp_switch_min_matches = n.min_positive_matches;
  p.obstacle_stop_distance_m = n.obstacle_stop_distance_m;
  p.contour_follow_timeout_s = n.obstacle_follow_s;
  p.avoid_wait_s = n.obstacle_wait_s;
  p.contour_leash_m = n.obstacle_leash_m;
  p.eq4_k_alpha = n.k_alpha;
  p.eq4_K_alpha_per_s = n.gain_alpha;
  p.homing_done_enter_error = n.homing_error_enter;
  p.homing_done_exit_error = n.homing_error_exit;
  p.homing_done_refine_error = n.homing_error_refine;
  p.homing_done_refine_s = n.homing_refine_s;
  static_assert(kMaxHomingAverageFrames == sm::kMaxHomingAverageFrames);
  p.homing_done_average_frames = n.homing_average_frames;
  p.homing_done_average_vectors = n.homing_average_vectors;
  p.homing_min_matches = n.homing_min_matches;
  p.homing_weak_view_min_matches = n.homing_weak_view_min_matches;
  p.homing_weak_view_odometry_m = n.homing_weak_view_odometry_m;
  p.homing_plateau_after_s = n.homing_plateau_after_s;
  p.homing_plateau_frames = n.homing_plateau_frames;
  p.homing_plateau_max_reference_matches = n.homing_plateau_max_reference_matches;
  p.side_limit_speed_mps = n.side_limit_speed_mps;
  p.side_limit_hold_s = n.side_limit_hold_s;
  p.homing_fail_timeout_s = n.homing_fail_s;
  p.homing_speed_gain = n.homing_speed_gain;
  p.homing_max_speed_mps = n.homing_max_speed_mps;
  p.homing_min_speed_mps = n.homing_min_speed_mps;
  p.final_heading_tolerance_rad = n.final_heading_tolerance_rad;
  p.camera_timeout_s =
      std::max(p.camera_timeout_s, 2.0 * static_cast<double>(c.camera.stale_timeout_ms) / 1000.0);
  return p;
}

// The server thread's side of the daemon: answers status from the snapshot mailbox, forwards
// motion and mapping commands to the control thread, and routes the replies back.
class Daemon::Handler : public RequestHandler {
 public:
  explicit Handler(Daemon& d) : d_(d) {}

  void OnRequest(CommandServer& server, ClientId client, const PeerCredentials& peer,
                 protocol::Request r) override {
    (void)peer;
    switch (r.command) {
      case Command::kPing:
        server.Send(client, protocol::FormatOk(r.id, {{"pong", true}}));
        return;
      case Command::kStatus: {
        auto s = d_.control_->snapshot().read();
        if (!s) {
          server.Send(client, protocol::FormatError(r.id, ErrorCode::kUnavailable,
                                                    "the control loop has not started yet"));
          return;
        }
        json j = SnapshotJson(*s, d_.config_.simulation(), d_.realtime_name(),
                              d_.config_.daemon.control_rate_hz);
        if (d_.robot_drive_)
          if (auto m = d_.robot_drive_->motor_state()) j["drives"] = DrivesJson(*m);
        if (d_.vision_) j["camera"] = d_.CameraJson();
        if (auto o = d_.perception_->obstacles.read(); o && o->valid)
          j["obstacles"] = {{"occupied_cells", o->occupied_count},
                            {"age_s", ToSeconds(d_.clock_->now() - o->stamp)}};
        server.Send(client, protocol::FormatOk(r.id, j));
        return;
      }
      case Command::kNodes:
      case Command::kEdges:
      case Command::kNodeShow:
      case Command::kMapExport:
        server.Send(client, MapQuery(r));
        return;
      default:
        break;
    }
    // Names and poses come from the taught graph before the command is queued.
    const std::shared_ptr<const CatalogSnapshot> snap = d_.catalog_.Get();
    const services::LoadedNode* node = nullptr;
    if (r.node.valid()) {
      node = Resolve(*snap, r.node);
      if (!node) {
        server.Send(client, protocol::FormatError(r.id, ErrorCode::kNotFound,
                                                  "no node " + NodeText(r.node) + " in the map"));
        return;
      }
    }
    ControlCommand c;
    c.token = next_token_++;
    c.command = r.command;
    c.node_id = node ? int64_t{node->id} : -1;
    if (node) {
      c.node_x_m = node->map_pose.x_m;
      c.node_y_m = node->map_pose.y_m;
      c.node_theta_rad = node->map_pose.theta_rad;
    }
    CopyText(c.name, r.name);
    c.v_mps = r.v_mps;
    c.w_radps = r.w_radps;
    c.duration_s = r.duration_s;
    if (!d_.commands_->try_enqueue(c)) {
      server.Send(client, protocol::FormatError(r.id, ErrorCode::kBusy,
                                                "the control thread's queue is full; retry"));
      return;
    }
    pending_[c.token] = Pending{client, r.id, r.command};
  }

  void OnWake(CommandServer& server) override {
    ControlReply rep;
    while (d_.replies_->try_dequeue(rep)) {
      auto it = pending_.find(rep.token);
      if (it == pending_.end()) continue;
      const Pending p = it->second;
      pending_.erase(it);
      if (rep.ok) {
        json result = {{"message", rep.message}};
        if (rep.node_id >= 0) result["node"] = rep.node_id;
        if (p.command == Command::kGoto) result["goal_seq"] = rep.goal_seq;
        server.Send(p.client, protocol::FormatOk(p.id, result));
      } else {
        server.Send(p.client, protocol::FormatError(p.id, rep.code, rep.message));
      }
    }
  }

  void OnDisconnect(ClientId client) override {
    // Replies still due to a gone client are dropped when they arrive (tokens stay unique).
    for (auto it = pending_.begin(); it != pending_.end();)
      it = it->second.client == client ? pending_.erase(it) : std::next(it);
  }

 private:
  static std::string NodeText(const protocol::NodeRef& n) {
    return n.id >= 0 ? std::to_string(n.id) : "'" + n.name + "'";
  }
  static const services::LoadedNode* Resolve(const CatalogSnapshot& snap,
                                             const protocol::NodeRef& ref) {
    for (const auto& n : snap.graph.nodes)
      if ((ref.id >= 0 && n.id == ref.id) || (ref.id < 0 && n.name == ref.name)) return &n;
    return nullptr;
  }

  // nodes, edges, node_show, map_export: from the committed graph (the catalog the storage
  // thread publishes) and, for reports and drawings, a read-only connection to the map file of
  // this thread's own (SQLite WAL readers never block the storage thread's writes).
  std::string MapQuery(const protocol::Request& r) {
    const std::shared_ptr<const CatalogSnapshot> snap = d_.catalog_.Get();
    if (r.command == Command::kNodes) {
      json list = json::array();
      for (const auto& n : snap->graph.nodes)
        list.push_back({{"id", n.id},
                        {"name", n.name},
                        {"x_m", n.map_pose.x_m},
                        {"y_m", n.map_pose.y_m},
                        {"theta_rad", n.map_pose.theta_rad},
                        {"score", n.score},
                        {"features", n.features.size()}});
      return protocol::FormatOk(r.id, {{"nodes", list}, {"count", list.size()}});
    }
    if (r.command == Command::kEdges) {
      json list = json::array();
      for (const auto& [a, b] : snap->graph.edges) list.push_back({{"from", a}, {"to", b}});
      return protocol::FormatOk(r.id, {{"edges", list}, {"count", list.size()}});
    }
    storage::MapStoreOptions ro;
    ro.read_only = true;
    auto map = map::TopoMap::Open(d_.db_path_, ro);
    if (!map.ok())
      return protocol::FormatError(r.id, ErrorCode::kUnavailable,
                                   "map " + d_.db_path_ + ": " + map.status().message());
    if (r.command == Command::kNodeShow) {
      const services::LoadedNode* n = Resolve(*snap, r.node);
      if (!n)
        return protocol::FormatError(r.id, ErrorCode::kNotFound,
                                     "no node " + NodeText(r.node) + " in the map");
      auto rep = map::MakeNodeReport(map->store(), map->graph(), n->id);
      if (!rep.ok())
        return protocol::FormatError(r.id, ErrorCode::kUnavailable, rep.status().message());
      json j = json::parse(rep->json, nullptr, false);
      if (j.is_discarded()) j = json::object();
      j["text"] = rep->text;
      return protocol::FormatOk(r.id, j);
    }
    if (r.format == protocol::Request::Format::kDot)
      return protocol::FormatOk(r.id, {{"dot", map::ExportDot(map->graph())}});
    std::vector<uint8_t> png;
    const cv::Mat img = map::DrawFloorPlan(map->graph());
    if (img.empty() || !cv::imencode(".png", img, png))
      return protocol::FormatError(r.id, ErrorCode::kInternal, "could not draw the map");
    return protocol::FormatOk(
        r.id, {{"png_base64", protocol::EncodeBase64(std::string_view(
                                  reinterpret_cast<const char*>(png.data()), png.size()))},
               {"width_px", img.cols},
               {"height_px", img.rows}});
  }

  struct Pending {
    ClientId client;
    json id;
    Command command;
  };
  Daemon& d_;
  uint64_t next_token_ = 1;
  std::map<uint64_t, Pending> pending_;
};

Daemon::Daemon(Config config, DaemonFlags flags)
    : config_(std::move(config)), flags_(std::move(flags)) {}

Daemon::~Daemon() {
  RequestShutdown();
  if (control_) control_->RequestStop();
  if (server_) server_->Stop();
  if (auto* sim = dynamic_cast<SimClock*>(clock_.get())) sim->shutdown();
  if (control_thread_.joinable()) control_thread_.join();
  if (server_thread_.joinable()) server_thread_.join();
  StopPerception();
  if (unlink_socket_) ::unlink(socket_path_.c_str());
}

void Daemon::RequestShutdown() {
  if (!shutdown_fd_) return;
  const uint64_t one = 1;
  ssize_t r = ::write(shutdown_fd_.get(), &one, sizeof(one));
  (void)r;
}

Status Daemon::Start() {
  if (!flags_.world_path.empty()) {
    if (!config_.simulation())
      return Status::Invalid("--world is only for a simulation config ([camera] driver = \"sim\")");
    config_.sim.world_path = flags_.world_path;
  }
  SetLogLevel(flags_.verbose ? LogLevel::kDebug : config_.daemon.log_level);

  // Signals are handled by the main thread's signalfd: block them before any thread starts so
  // every thread inherits the mask.
  sigset_t mask;
  sigemptyset(&mask);
  sigaddset(&mask, SIGINT);
  sigaddset(&mask, SIGTERM);
  sigaddset(&mask, SIGHUP);
  if (pthread_sigmask(SIG_BLOCK, &mask, nullptr) != 0) return Status::Invalid("pthread_sigmask");
  std::signal(SIGPIPE, SIG_IGN);
  signal_fd_.reset(::signalfd(-1, &mask, SFD_CLOEXEC | SFD_NONBLOCK));
  if (!signal_fd_) return Status::FromErrno(errno, "signalfd");
  shutdown_fd_.reset(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  if (!shutdown_fd_) return Status::FromErrno(errno, "eventfd");

  auto notifier = SystemdNotifier::FromEnvironment();
  if (!notifier) return notifier.take_status();
  notifier_ = std::move(*notifier);

  // The map database: --db, [daemon] db_path, $STATE_DIRECTORY/map.db, ./omninav-map.db.
  db_path_ = flags_.db_path;
  if (db_path_.empty()) db_path_ = config_.daemon.db_path;
  if (db_path_.empty()) {
    const char* sd = std::getenv("STATE_DIRECTORY");
    db_path_ = sd && *sd ? std::string(sd).substr(0, std::string(sd).find(':')) + "/map.db"
                         : "omninav-map.db";
  }

  // The command socket: --socket wins; else systemd's; else the configured/default path.
  ListenSocket listener;
  if (flags_.socket_path.empty()) {
    auto activated = ListenSocketFromSystemd();
    if (!activated) return activated.take_status();
    listener = std::move(*activated);
  }
  if (!listener.fd) {
    socket_path_ = DefaultSocketPath(flags_.socket_path, config_.daemon.socket_path);
    auto bound = BindListenSocket(socket_path_, config_.daemon.socket_mode);
    if (!bound) return bound.take_status();
    listener = std::move(*bound);
    unlink_socket_ = true;
  } else {
    socket_path_ = "(socket activation)";
  }

  if (config_.simulation()) {
    clock_ = std::make_unique<SimClock>();
  } else {
    clock_ = std::make_unique<MonotonicClock>();
  }
  commands_ = std::make_unique<CommandQueue>(kQueueCapacity);
  replies_ = std::make_unique<ReplyQueue>(kQueueCapacity);

  ControlLoop::Options co;
  co.rate_hz = config_.daemon.control_rate_hz;
  co.max_speed_mps = config_.nav.max_speed_mps;
  co.max_turn_rate_radps = config_.nav.max_turn_rate_radps;
  co.simulation = config_.simulation();
  co.speed_up = config_.sim.speed_up;
  ControlLoop::Hooks hooks;
  hooks.wake_server = [this] { server_->Wake(); };
  co.params = ParamsFromConfig(config_);
  if (Status s = co.params.Validate(); !s.ok()) return Status::Invalid("[nav]: " + s.message());

  if (config_.simulation()) {
    auto world = sim::LoadWorld(config_.sim.world_path);
    if (!world) return world.take_status();
    world_ = std::make_unique<sim::World>(std::move(*world));
    auto robot = SimRobot::Create(static_cast<SimClock&>(*clock_), config_, *world_);
    if (!robot) return robot.take_status();
    motion_ = std::move(*robot);
  } else {
    // The CAN thread starts here: the master brings the drives up while the rest starts.
    RobotDriveOptions ro;
    ro.realtime = config_.daemon.realtime;
    ro.realtime_priority = config_.daemon.realtime_priority;
    ro.on_realtime = [this](bool granted) {
      if (!granted) can_realtime_refused_.store(true);
    };
    auto drive = RobotDrive::Open(config_, *clock_, std::move(ro));
    if (!drive) return drive.take_status();
    robot_drive_ = drive->get();
    motion_ = std::move(*drive);
    OMNI_INFO(kLog, "robot mode: CiA 402 master on %s (nodes %d, %d%s)",
              config_.can.interface.c_str(), config_.can.left_node_id, config_.can.right_node_id,
              config_.can.head_node_id ? ", pan head" : "");
  }
  if (Status s = StartPerception(); !s.ok()) return s;
  if (sensors_) {
    hooks.before_step = [this](Timestamp t) { sensors_->BeforeStep(t, motion_->truth()); };
  }
  control_ = std::make_unique<ControlLoop>(*clock_, co, std::move(hooks), *commands_, *replies_,
                                           motion_.get(), perception_.get());

  handler_ = std::make_unique<Handler>(*this);
  CommandServer::Options so;
  so.max_request_bytes = static_cast<size_t>(config_.daemon.max_request_bytes);
  so.max_clients = config_.daemon.max_clients;
  so.policy = PeerPolicy(::geteuid(), ::getegid(), config_.daemon.allowed_uids,
                         config_.daemon.allowed_gids);
  auto server = CommandServer::Create(std::move(listener.fd), so, handler_.get());
  if (!server) return server.take_status();
  server_ = std::move(*server);

  if (config_.daemon.realtime) {
    // Lock memory before the threads start so their stacks are locked too (MCL_FUTURE).
    if (::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
      OMNI_WARN(kLog,
                "realtime: mlockall refused (%s); running degraded, page faults may delay the "
                "control loop (grant CAP_IPC_LOCK or LimitMEMLOCK=infinity)",
                std::strerror(errno));
      realtime_.store(kRtDegraded);
    } else {
      realtime_.store(kRtOn);
    }
  }

  server_thread_ = std::thread([this] {
    pthread_setname_np(pthread_self(), "omni-server");
    Status s = server_->Run();
    if (!s.ok()) {
      OMNI_ERR(kLog, "command server failed: %s", s.ToString().c_str());
      server_failed_.store(true);
      RequestShutdown();
    }
  });
  StartControlThread();

  OMNI_NOTICE(kLog, "omninavd %s: config %s, socket %s, map %s%s%s",
              config_.simulation() ? "simulation" : "robot", config_.source_path.c_str(),
              socket_path_.c_str(), db_path_.c_str(), config_.simulation() ? ", world " : "",
              config_.simulation() ? config_.sim.world_path.c_str() : "");
  return Status::Ok();
}

void Daemon::StartControlThread() {
  const bool want_rt = config_.daemon.realtime;
  const int prio = config_.daemon.realtime_priority;
  control_thread_ = std::thread([this, want_rt, prio] {
    pthread_setname_np(pthread_self(), "omni-control");
    if (want_rt) {
      sched_param sp{};
      sp.sched_priority = prio;
      const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
      if (err != 0) {
        OMNI_WARN(kLog,
                  "realtime: SCHED_FIFO priority %d refused (%s); the control loop runs "
                  "degraded at normal priority (grant CAP_SYS_NICE or LimitRTPRIO=%d)",
                  prio, std::strerror(err), prio);
        realtime_.store(kRtDegraded);
      } else {
        OMNI_INFO(kLog, "realtime: control thread SCHED_FIFO priority %d", prio);
      }
    }
    control_->Run();
  });
}

Status Daemon::StartPerception() {
  perception_ = std::make_unique<Perception>();
  storage_ = std::make_unique<StorageWorker>(*perception_, catalog_);
  if (Status s = storage_->Open(db_path_); !s.ok()) return s;
  storage_thread_ = std::thread([this] {
    pthread_setname_np(pthread_self(), "omni-storage");
    storage_->Run();
  });
  if (!config_.simulation()) return StartRobotCamera();
  auto sensors = SimSensors::Create(*world_, config_, *perception_);
  if (!sensors) return sensors.take_status();
  sensors_ = std::move(*sensors);
  auto features = services::PanoramaFeatures::Create(config_.camera.omni);
  if (!features) return features.take_status();
  VisionWorker::Options vo;
  vo.light_name = [this] { return sensors_->light(); };
  vo.frame_done = [this] { sensors_->FrameDone(); };
  vision_ = std::make_unique<VisionWorker>(*perception_, catalog_, sensors_->camera(),
                                           std::move(*features), std::move(vo));
  vision_thread_ = std::thread([this] {
    pthread_setname_np(pthread_self(), "omni-vision");
    vision_->Run();
  });
  if (sensors_->stereo_enabled()) {
    stereo_thread_ = std::thread([this] {
      pthread_setname_np(pthread_self(), "omni-stereo");
      sensors_->RunStereo();
    });
  }
  return Status::Ok();
}

// Robot mode: the omni camera on V4L2 feeds the vision thread, which opens it (and keeps
// retrying while it is absent, and reconnects when it goes away).
Status Daemon::StartRobotCamera() {
  V4l2CameraOptions co;
  co.device = config_.camera.device;
  co.width_px = config_.camera.width_px;
  co.height_px = config_.camera.height_px;
  co.frame_rate_hz = config_.camera.fps;
  // Silence for longer than twice the stale time means the camera is gone: reopen it. (The
  // stall clock runs while a frame is being processed too, so it must exceed the vision's
  // per-frame time.)
  co.stall_timeout = std::max<Duration>(
      std::chrono::seconds(2), 2 * std::chrono::milliseconds(config_.camera.stale_timeout_ms));
  camera_ = std::make_unique<V4l2Camera>(co);
  auto features = services::PanoramaFeatures::Create(config_.camera.omni);
  if (!features) return features.take_status();
  VisionWorker::Options vo;
  vision_ = std::make_unique<VisionWorker>(*perception_, catalog_, *camera_, std::move(*features),
                                           std::move(vo));
  vision_thread_ = std::thread([this] {
    pthread_setname_np(pthread_self(), "omni-vision");
    vision_->Run();
  });
  if (!config_.stereo.enabled) return Status::Ok();
  // The stereo pair: two V4L2 cameras paired by timestamp -> the obstacle thread, registered
  // through the pan head's measured angle when the head reports one.
  for (auto [dst, device] : {std::pair{&stereo_left_, &config_.stereo.left_device},
                             std::pair{&stereo_right_, &config_.stereo.right_device}}) {
    V4l2CameraOptions so;
    so.device = *device;
    so.width_px = config_.stereo.width_px;
    so.height_px = config_.stereo.height_px;
    so.frame_rate_hz = config_.stereo.fps;
    *dst = std::make_unique<V4l2Camera>(so);
  }
  RobotStereo::PanFn pan = [this]() -> std::optional<double> {
    if (!robot_drive_) return std::nullopt;
    const auto m = robot_drive_->motor_state();
    if (!m || !m->head.present || !m->head.position_valid) return std::nullopt;
    return m->head.position_rad;
  };
  auto stereo = RobotStereo::Create(*perception_, *stereo_left_, *stereo_right_, config_.stereo,
                                    std::move(pan));
  if (!stereo) return stereo.take_status();
  robot_stereo_ = std::move(*stereo);
  stereo_thread_ = std::thread([this] {
    pthread_setname_np(pthread_self(), "omni-stereo");
    robot_stereo_->Run();
  });
  return Status::Ok();
}

void Daemon::StopPerception() {
  if (sensors_) sensors_->RequestStop();
  if (robot_stereo_) robot_stereo_->RequestStop();
  if (vision_) vision_->RequestStop();
  if (vision_thread_.joinable()) vision_thread_.join();
  if (stereo_thread_.joinable()) stereo_thread_.join();
  if (storage_) storage_->RequestStop();
  if (storage_thread_.joinable()) storage_thread_.join();
}

nlohmann::json Daemon::CameraJson() const {
  const double stale_s = static_cast<double>(config_.camera.stale_timeout_ms) / 1000.0;
  const auto vs = perception_->vision_status.read();
  if (!vs || vs->frames == 0)
    return {{"frames", 0}, {"stale", true}, {"device", config_.camera.device}};
  const double age_s = ToSeconds(clock_->now() - vs->stamp);
  return {{"frames", vs->frames},
          {"age_s", age_s},
          {"stale", age_s > stale_s},
          {"device", config_.camera.device}};
}

const char* Daemon::realtime_name() const {
  if (can_realtime_refused_.load()) return "degraded";
  switch (realtime_.load()) {
    case kRtOn:
      return "on";
    case kRtDegraded:
      return "degraded";
    default:
      return "off";
  }
}

std::string Daemon::StatusLine(const StateSnapshot& s) const {
  std::string line = std::string(s.state);
  if (s.substate[0]) line += "/" + std::string(s.substate);
  if (s.fault[0]) line += " fault: " + std::string(s.fault);
  char buf[96];
  std::snprintf(buf, sizeof(buf), " pose %.2f,%.2f,%.0fdeg", s.x_m, s.y_m,
                s.theta_rad * 57.29577951308232);
  line += buf;
  if (realtime_.load() == kRtDegraded || can_realtime_refused_.load())
    line += " (realtime degraded)";
  return line;
}

int Daemon::Run() {
  // The watchdog timer ticks at half the systemd interval (or 1 s, for STATUS updates).
  const Duration wd = notifier_.watchdog_interval();
  const Duration tick = wd.count() > 0 ? std::min<Duration>(wd / 2, std::chrono::seconds(1))
                                       : Duration(std::chrono::seconds(1));
  timer_fd_.reset(::timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC | TFD_NONBLOCK));
  if (!timer_fd_) {
    OMNI_ERR(kLog, "timerfd_create: %s", std::strerror(errno));
    return 1;
  }
  itimerspec its{};
  its.it_interval.tv_sec = tick.count() / 1000000000;
  its.it_interval.tv_nsec = tick.count() % 1000000000;
  its.it_value = its.it_interval;
  ::timerfd_settime(timer_fd_.get(), 0, &its, nullptr);

  // READY once the control loop has run its first cycle: the daemon answers status by then.
  uint64_t last_cycles = 0;
  bool ready = false;
  std::string last_status;
  pollfd fds[3] = {
      {signal_fd_.get(), POLLIN, 0}, {timer_fd_.get(), POLLIN, 0}, {shutdown_fd_.get(), POLLIN, 0}};
  bool stop = false;
  while (!stop) {
    if (!ready && control_->cycles() > 0) {
      ready = true;
      (void)notifier_.Ready();
      OMNI_NOTICE(kLog, "ready");
    }
    const int n = ::poll(fds, 3, ready ? -1 : 5);
    if (n < 0 && errno != EINTR) {
      OMNI_ERR(kLog, "poll: %s", std::strerror(errno));
      break;
    }
    if (fds[0].revents & POLLIN) {
      signalfd_siginfo si{};
      while (::read(signal_fd_.get(), &si, sizeof(si)) == sizeof(si)) {
        if (si.ssi_signo == SIGHUP) {
          auto s = control_->snapshot().read();
          OMNI_NOTICE(kLog, "SIGHUP: %s (the config is read once at start; restart to reload)",
                      s ? StatusLine(*s).c_str() : "starting");
        } else {
          OMNI_NOTICE(kLog, "%s: stopping", strsignal(static_cast<int>(si.ssi_signo)));
          stop = true;
        }
      }
    }
    if (fds[2].revents & POLLIN) stop = true;
    if (fds[1].revents & POLLIN) {
      uint64_t expirations;
      ssize_t r = ::read(timer_fd_.get(), &expirations, sizeof(expirations));
      (void)r;
      const uint64_t cycles = control_->cycles();
      if (cycles > last_cycles) {
        // Only a control loop that advanced keeps systemd's watchdog quiet.
        if (wd.count() > 0) (void)notifier_.Watchdog();
      } else if (ready) {
        static LogCounter stalled;
        if (stalled.first())
          OMNI_ERR(kLog, "control loop stalled at cycle %llu; withholding WATCHDOG=1",
                   static_cast<unsigned long long>(cycles));
      }
      last_cycles = cycles;
      if (auto s = control_->snapshot().read()) {
        std::string line = StatusLine(*s);
        // Pose changes every tick while moving; report state changes promptly, pose at most
        // every tick.
        if (line != last_status) {
          (void)notifier_.SetStatus(line);
          last_status = line;
        }
      }
    }
  }

  (void)notifier_.Stopping();
  (void)notifier_.SetStatus("stopping");
  // Order: stop accepting commands, then the control loop (which publishes zero motion last).
  server_->Stop();
  if (server_thread_.joinable()) server_thread_.join();
  control_->RequestStop();
  if (auto* sim = dynamic_cast<SimClock*>(clock_.get())) sim->shutdown();
  if (control_thread_.joinable()) control_thread_.join();
  StopPerception();
  if (unlink_socket_) {
    ::unlink(socket_path_.c_str());
    unlink_socket_ = false;
  }
  OMNI_NOTICE(kLog, "stopped");
  return server_failed_.load() ? 1 : 0;
}

}  // namespace omninav
