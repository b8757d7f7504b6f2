// Daemon: omninavd assembled from its parts. Start() opens the socket, builds the clock, the
// queues and the threads from the Config; Run() is the main thread's loop: a signalfd for
// SIGINT/SIGTERM (stop) and SIGHUP (log the state; the config is read once at start), a timerfd
// that sends WATCHDOG=1 to systemd only when the control loop advanced since the last ping, and
// STATUS= lines when the state changes.
//
// Threads: command server (epoll), control (fixed rate; SCHED_FIFO when [daemon] realtime and
// permitted), storage (map file, planner), vision (omni camera -> features -> homing observation,
// localization, node views) and stereo obstacles (simulation: the rendered pair; robot: two V4L2
// cameras, robot_stereo.h). They talk
// through Perception (perception.h). Simulation runs them in lockstep with the control loop.
//
// Thread-safety: construct, Start() and Run() on the main thread; the object owns every thread
// and joins them before Run() returns.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "daemon/config/config.h"
#include "daemon/runtime/control_loop.h"
#include "daemon/runtime/motion.h"
#include "daemon/runtime/node_catalog.h"
#include "daemon/runtime/notify.h"
#include "daemon/runtime/perception.h"
#include "daemon/runtime/sim_sensors.h"
#include "daemon/runtime/storage_worker.h"
#include "daemon/runtime/vision_worker.h"
#include "daemon/server/command_server.h"
#include "drivers/base/clock.h"
#include "drivers/sim/world.h"

namespace omninav {

class RobotDrive;
class RobotStereo;

// The state machine's tunables from the config's [nav] section.
sm::Params ParamsFromConfig(const Config& config);

struct DaemonFlags {
  std::string config_path;
  std::string socket_path;  // --socket: overrides config and systemd's socket
  std::string db_path;      // --db
  std::string world_path;   // --world (simulation)
  bool verbose = false;     // -v
};

class Daemon {
 public:
  Daemon(Config config, DaemonFlags flags);
  ~Daemon();

  // Opens everything and starts the threads. An error here is fatal and has a clear message.
  Status Start();
  // Blocks until SIGINT/SIGTERM (or RequestShutdown), then stops every thread in order.
  // Returns the process exit code.
  int Run();
  void RequestShutdown();  // any thread

  const std::string& socket_path() const { return socket_path_; }
  const std::string& db_path() const { return db_path_; }

 private:
  class Handler;
  void StartControlThread();
  Status StartPerception();
  Status StartRobotCamera();
  // Status's "camera": frames seen by the vision thread and the newest one's age (server thread).
  nlohmann::json CameraJson() const;
  void StopPerception();
  std::string StatusLine(const StateSnapshot& s) const;

  Config config_;
  DaemonFlags flags_;
  std::string socket_path_, db_path_;
  bool unlink_socket_ = false;
  // Realtime scheduling as achieved: written by the main and control threads, read by the
  // server thread.
  enum Realtime : int { kRtOff = 0, kRtOn = 1, kRtDegraded = 2 };
  std::atomic<int> realtime_{kRtOff};
  std::atomic<bool> can_realtime_refused_{false};  // written by the CAN thread
  const char* realtime_name() const;

  std::unique_ptr<Clock> clock_;
  std::unique_ptr<sim::World> world_;
  std::unique_ptr<MotionBackend> motion_;
  RobotDrive* robot_drive_ = nullptr;  // motion_ in robot mode (status reads its mailbox)
  std::unique_ptr<CommandQueue> commands_;
  std::unique_ptr<ReplyQueue> replies_;
  std::unique_ptr<Perception> perception_;
  NodeCatalog catalog_;
  std::unique_ptr<StorageWorker> storage_;
  std::unique_ptr<SimSensors> sensors_;
  std::unique_ptr<FrameSource> camera_;                      // robot mode: the omni camera (V4L2)
  std::unique_ptr<FrameSource> stereo_left_, stereo_right_;  // robot mode: the stereo pair
  std::unique_ptr<RobotStereo> robot_stereo_;
  std::unique_ptr<VisionWorker> vision_;
  std::thread storage_thread_, vision_thread_, stereo_thread_;
  std::unique_ptr<ControlLoop> control_;
  std::unique_ptr<Handler> handler_;
  std::unique_ptr<CommandServer> server_;
  SystemdNotifier notifier_;
  UniqueFd signal_fd_, timer_fd_, shutdown_fd_;
  std::thread server_thread_, control_thread_;
  std::atomic<bool> server_failed_{false};
};

}  // namespace omninav
