// Config: omninavd's configuration, parsed once from TOML into typed structs.
//
// Units are in the names (cmd_timeout_ms, max_speed_mps). Parsing is strict: an unknown key, a
// wrong type or an out-of-range value is an error whose message names the file, the table and the
// key ("omninav.toml: [can] wheel_radius_m = -0.1: must be in (0, 1]"). All errors of a file are
// reported together, one per line, so a user fixes them in one pass.
//
// Relative paths (the simulator's world) are resolved against the config file's folder first,
// then against the installed data dir (${datadir}/omninav), so the same file works from a source
// checkout (etc/omninav-sim.toml -> etc/worlds/apartment.json) and when installed
// (/etc/omninav/omninav-sim.toml -> /usr/share/omninav/worlds/apartment.json).
//
// Thread-safety: plain values. Parse*/Load* may be called from any thread (start-up only; this is
// the one place where exceptions are used internally, and they never leave these functions).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/base/log.h"
#include "drivers/base/status.h"
#include "drivers/camera/omni_calibration.h"

namespace omninav {

struct DaemonConfig {
  // Empty: socket activation if systemd passed a socket, else $RUNTIME_DIRECTORY/omninavd.sock,
  // else /run/omninav/omninavd.sock.
  std::string socket_path;
  // Empty: $STATE_DIRECTORY/map.db, else ./omninav-map.db.
  std::string db_path;
  LogLevel log_level = LogLevel::kInfo;
  double control_rate_hz = 100.0;
  bool realtime = false;       // SCHED_FIFO + mlockall for the control and CAN threads
  int realtime_priority = 50;  // SCHED_FIFO priority, 1..99
  // Peers allowed on the socket besides root and the daemon's own uid. Empty lists and the
  // default socket mode 0660 mean "the daemon's user and group".
  std::vector<uint32_t> allowed_uids;
  std::vector<uint32_t> allowed_gids;
  uint32_t socket_mode = 0660;
  int64_t max_request_bytes = 64 * 1024;
  int max_clients = 64;
};

struct CameraConfig {
  enum class Driver { kV4l2, kSim };
  Driver driver = Driver::kV4l2;
  std::string device = "/dev/video0";
  int width_px = 640;
  int height_px = 480;
  double fps = 15.0;
  // Frames older than this are stale: the motion stops (fail-safe).
  int64_t stale_timeout_ms = 500;
  OmniCalibration omni;
};

struct StereoConfig {
  bool enabled = true;
  std::string left_device = "/dev/video1";
  std::string right_device = "/dev/video2";
  int width_px = 320;
  int height_px = 240;
  double fps = 10.0;
  double baseline_m = 0.12;
  double focal_length_px = 160.0;  // +-45 deg at 320 px; SGBM at 64 px reaches 0.30 m
  double mount_height_m = 0.45;    // the head's tilt axis above the floor
  double mount_forward_m = 0.15;   // the pan axis ahead of the robot's centre
  double tilt_rad = 0.30;          // the pair pitched down (positive)
  int64_t max_skew_ms = 5;         // left and right frames further apart are not a pair
  int num_disparities = 64;        // multiple of 16
  int block_size = 9;              // odd
  double max_range_m = 3.0;
  double grid_cell_m = 0.05;
  double grid_size_m = 4.0;
  double grid_decay_s = 1.5;
};

struct CanConfig {
  enum class Driver { kSocketCan, kSim };
  Driver driver = Driver::kSocketCan;
  std::string interface = "can0";
  int master_node_id = 0x7F;
  int left_node_id = 1;
  int right_node_id = 2;
  int head_node_id = 3;  // pan-tilt head of the stereo pair; 0 = no head
  int64_t sync_period_ms = 10;
  int64_t heartbeat_period_ms = 100;
  int64_t drive_heartbeat_timeout_ms = 300;  // consumer time programmed into the drives
  int64_t cmd_timeout_ms = 200;              // stale wheel commands are replaced by zero
  // The master's side of the link (defaults are drivers/motor's; stretch them for an emulated
  // VM, never on a robot without a reason).
  int64_t drive_heartbeat_period_ms = 100;  // producer heartbeat programmed into the drives
  int64_t drive_lost_timeout_ms = 350;      // no drive heartbeat this long: the drive is lost
  int64_t odometry_timeout_ms = 50;         // no TPDO2 this long: the wheels are held
  int64_t sdo_timeout_ms = 50;              // per SDO transfer during configuration
  int64_t boot_timeout_ms = 1000;           // NMT reset -> boot-up
  int64_t start_timeout_ms = 500;           // NMT start -> operational
  double wheel_radius_m = 0.08;
  double track_width_m = 0.40;
  int64_t counts_per_rev = 4096;  // encoder counts per wheel revolution (after the gearbox)
  bool left_inverted = false;
  bool right_inverted = true;  // mirrored mounting: forward is negative on the right drive
  double max_wheel_speed_mps = 0.8;
  double accel_mps2 = 1.0;
};

// The state machine's bound (sm::kMaxHomingAverageFrames; daemon.cpp asserts they agree). Kept
// here so the config library does not depend on the navigation one.
inline constexpr int kMaxHomingAverageFrames = 16;

struct NavConfig {
  double max_speed_mps = 0.4;
  double max_turn_rate_radps = 1.0;
  double match_ratio = 0.7;        // Lowe ratio test for feature matches
  double localize_ratio = 0.7;     // accept the best node only if r_second / r_best <= this
  int min_positive_matches = 25;   // leave general positioning when this many are seen
  double odometry_bound_m = 0.30;  // ... or when odometry is this close to the target
  double align_tolerance_rad = 0.08;
  double obstacle_wait_s = 2.0;    // stand and look this long before going round what blocks
  double obstacle_follow_s = 6.0;  // contour following, then head to the target again
  double obstacle_leash_m = 0.7;   // ... or once it leads this far off the approach's line (0: off)
  double obstacle_stop_distance_m = 0.35;
  double homing_error_enter = 0.05;     // pose stabilization ends below this image error ...
  double homing_error_exit = 0.08;      // ... and resumes above this (hysteresis)
  double homing_error_refine = 0.0;     // a goal settles at once only below this (0: off) ...
  double homing_refine_s = 4.0;         // ... and below enter after homing on this long
  int homing_average_frames = 3;        // settling decided on the mean error of this many frames
                                        // (at most kMaxHomingAverageFrames) ...
  bool homing_average_vectors = false;  // ... true: the norm of their mean home vector (sm::Params)
  double homing_fail_s = 5.0;           // too few matches for this long: relocalize and replan
  int homing_min_matches = 12;
  // A stop whose view stayed below homing_min_matches but at or above this, with a small image
  // error, is reached where trusted odometry puts the robot within homing_weak_view_odometry_m
  // of the node (0: off; sm::Params::homing_weak_view_min_matches says why).
  int homing_weak_view_min_matches = 0;
  double homing_weak_view_odometry_m = 0.15;
  // A stop that has homed this long without settling is settled when, over the newest
  // homing_plateau_frames frames, their mean error is within homing_error_exit and their mean
  // home vector within homing_error_enter (0: off; sm::Params::homing_plateau_after_s says why).
  double homing_plateau_after_s = 0.0;
  int homing_plateau_frames = 10;
  // ... only at a node whose own view had fewer positive matches than this (0: any node).
  int homing_plateau_max_reference_matches = 40;
  // GENERAL_POSITIONING's speed limit while someone the stereo grid saw come there (a moving
  // cell) is beside the robot (0: off; sm::Params::side_limit_speed_mps says why).
  double side_limit_speed_mps = 0.2;
  // ... held on this long after someone moving was last within 0.9 m (0: only while the grid
  // holds them; sm::Params::side_limit_hold_s says why).
  double side_limit_hold_s = 6.0;
  double k_alpha = -2.0;            // Eq. 4: v = exp(k_alpha * alpha^2) |v|, k_alpha < 0
  double gain_alpha = 1.2;          // Eq. 4: omega = K_alpha * alpha
  double min_waypoint_score = 0.5;  // entropy score below which a node is a poor waypoint
  double homing_speed_gain = 0.5;   // homing vector norm -> m/s in pose stabilization
  double homing_max_speed_mps = 0.2;
  double homing_min_speed_mps = 0.0;          // Eq. 4's crawl near the goal raised to this (0: off)
  double final_heading_tolerance_rad = 0.03;  // at the goal: aligned to its stored heading
};

struct SimConfig {
  enum class Lighting { kDay, kNight, kCycle };
  std::string world_path;  // resolved (absolute or relative to the process' cwd)
  uint64_t seed = 1;
  // Simulated seconds per wall-clock second; 0 = as fast as the machine allows.
  double speed_up = 10.0;
  // The control thread waits for the vision result of the frame rendered at its time, so a run
  // is reproducible from the seed regardless of machine load.
  bool lockstep = true;
  Lighting lighting = Lighting::kDay;
  double lighting_cycle_s = 600.0;
  int people = -1;  // -1: the world's own count
};

struct Config {
  std::string source_path;  // the file it came from ("" for text)
  DaemonConfig daemon;
  CameraConfig camera;
  StereoConfig stereo;
  CanConfig can;
  NavConfig nav;
  SimConfig sim;
  // A config is a simulation iff either driver is "sim"; both must then agree.
  bool simulation() const { return camera.driver == CameraConfig::Driver::kSim; }
};

// Where the installed worlds live (${CMAKE_INSTALL_FULL_DATADIR}/omninav).
std::string InstalledDataDir();

// Parses TOML text. `source_name` prefixes messages; relative paths resolve against `base_dir`
// (then the installed data dir). Never throws.
Result<Config> ParseConfig(std::string_view text, std::string_view source_name,
                           const std::string& base_dir);
// Reads and parses a file. Never throws.
Result<Config> LoadConfig(const std::string& path);

// Resolves `path` as the config loader does: absolute stays, else base_dir/path if it exists,
// else data_dir/path if it exists, else base_dir/path (so the error names where it looked first).
std::string ResolveDataPath(const std::string& path, const std::string& base_dir);

const char* ToString(CameraConfig::Driver d);
const char* ToString(CanConfig::Driver d);
const char* ToString(SimConfig::Lighting l);

}  // namespace omninav
