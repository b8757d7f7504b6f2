#include "daemon/config/config.h"

#include <sys/stat.h>

#include <toml++/toml.h>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#ifndef OMNINAV_DATADIR
#define OMNINAV_DATADIR "/usr/share/omninav"
#endif

namespace omninav {
namespace {

bool Exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

// Reads one TOML table with strict rules: every key the schema asks for is consumed, and
// Finish() reports every key that nobody asked for. Errors accumulate in a shared list.
class TableReader {
 public:
  TableReader(const toml::table* table, std::string name, std::vector<std::string>* errors)
      : table_(table), name_(std::move(name)), errors_(errors) {}

  void Real(const char* key, double* out, double lo, double hi, bool lo_open = false) {
    const toml::node* n = Take(key);
    if (!n) return;
    double v;
    if (auto f = n->as_floating_point()) {
      v = f->get();
    } else if (auto i = n->as_integer()) {
      v = static_cast<double>(i->get());
    } else {
      Error(key, "expected a number");
      return;
    }
    if (!std::isfinite(v) || v > hi || (lo_open ? v <= lo : v < lo)) {
      std::ostringstream os;
      os << "= " << v << ": must be in " << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
      Error(key, os.str());
      return;
    }
    *out = v;
  }

  template <typename Int>
  void Integer(const char* key, Int* out, int64_t lo, int64_t hi) {
    const toml::node* n = Take(key);
    if (!n) return;
    auto i = n->as_integer();
    if (!i) {
      Error(key, "expected an integer");
      return;
    }
    const int64_t v = i->get();
    if (v < lo || v > hi) {
      Error(key, "= " + std::to_string(v) + ": must be in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
      return;
    }
    *out = static_cast<Int>(v);
  }

  void Bool(const char* key, bool* out) {
    const toml::node* n = Take(key);
    if (!n) return;
    auto b = n->as_boolean();
    if (!b) {
      Error(key, "expected true or false");
      return;
    }
    *out = b->get();
  }

  void String(const char* key, std::string* out, bool allow_empty = true) {
    const toml::node* n = Take(key);
    if (!n) return;
    auto s = n->as_string();
    if (!s) {
      Error(key, "expected a string");
      return;
    }
    if (!allow_empty && s->get().empty()) {
      Error(key, "must not be empty");
      return;
    }
    *out = s->get();
  }

  // A string that must be one of `choices`; returns the index chosen (or leaves *out alone).
  template <typename E>
  void Enum(const char* key, E* out, const std::vector<std::pair<const char*, E>>& choices) {
    const toml::node* n = Take(key);
    if (!n) return;
    auto s = n->as_string();
    std::string allowed;
    for (const auto& [name, value] : choices) {
      if (!allowed.empty()) allowed += " | ";
      allowed += std::string("\"") + name + "\"";
      if (s && s->get() == name) {
        *out = value;
        return;
      }
    }
    Error(key, (s ? "= \"" + s->get() + "\": " : std::string()) + "expected " + allowed);
  }

  void UintList(const char* key, std::vector<uint32_t>* out) {
    const toml::node* n = Take(key);
    if (!n) return;
    auto a = n->as_array();
    if (!a) {
      Error(key, "expected an array of integers");
      return;
    }
    out->clear();
    for (const auto& e : *a) {
      auto i = e.as_integer();
      if (!i || i->get() < 0 || i->get() > std::numeric_limits<uint32_t>::max()) {
        Error(key, "expected an array of integers in [0, 4294967295]");
        return;
      }
      out->push_back(static_cast<uint32_t>(i->get()));
    }
  }

  void RealArray3(const char* key, std::array<double, 3>* out) {
    const toml::node* n = Take(key);
    if (!n) return;
    auto a = n->as_array();
    if (!a || a->size() != 3) {
      Error(key, "expected an array of 3 numbers");
      return;
    }
    std::array<double, 3> v{};
    for (size_t k = 0; k < 3; ++k) {
      const toml::node* e = a->get(k);
      if (!e) {
        Error(key, "expected an array of 3 numbers");
        return;
      }
      if (auto f = e->as_floating_point()) {
        v[k] = f->get();
      } else if (auto i = e->as_integer()) {
        v[k] = static_cast<double>(i->get());
      } else {
        Error(key, "expected an array of 3 numbers");
        return;
      }
      if (!std::isfinite(v[k])) {
        Error(key, "expected finite numbers");
        return;
      }
    }
    *out = v;
  }

  // A sub-table, or nullptr when absent (then its defaults apply).
  const toml::table* Table(const char* key) {
    const toml::node* n = Take(key);
    if (!n) return nullptr;
    if (!n->is_table()) {
      Error(key, "expected a table [" + Qualified(key) + "]");
      return nullptr;
    }
    return n->as_table();
  }

  void Finish() {
    if (!table_) return;
    for (const auto& [k, v] : *table_) {
      const std::string key(k.str());
      if (!seen_.count(key)) {
        (void)v;
        errors_->push_back(Where() + "unknown key '" + key + "'");
      }
    }
  }

  void Error(const char* key, const std::string& what) {
    errors_->push_back(Where() + key + (what.rfind("= ", 0) == 0 ? " " : ": ") + what);
  }
  std::string Qualified(const char* key) const {
    return name_.empty() ? std::string(key) : name_ + "." + key;
  }

 private:
  const toml::node* Take(const char* key) {
    seen_.insert(key);
    if (!table_) return nullptr;
    return table_->get(key);
  }
  std::string Where() const { return name_.empty() ? std::string() : "[" + name_ + "] "; }

  const toml::table* table_;
  std::string name_;
  std::vector<std::string>* errors_;
  std::set<std::string> seen_;
};

void ReadDaemon(TableReader& r, DaemonConfig& c) {
  r.String("socket", &c.socket_path);
  r.String("db_path", &c.db_path);
  r.Enum<LogLevel>("log_level", &c.log_level,
                   {{"error", LogLevel::kErr},
                    {"warning", LogLevel::kWarning},
                    {"notice", LogLevel::kNotice},
                    {"info", LogLevel::kInfo},
                    {"debug", LogLevel::kDebug}});
  r.Real("control_rate_hz", &c.control_rate_hz, 5.0, 1000.0);
  r.Bool("realtime", &c.realtime);
  r.Integer("realtime_priority", &c.realtime_priority, 1, 99);
  r.UintList("allowed_uids", &c.allowed_uids);
  r.UintList("allowed_gids", &c.allowed_gids);
  r.Integer("socket_mode", &c.socket_mode, 0, 0777);
  r.Integer("max_request_bytes", &c.max_request_bytes, 256, 16 * 1024 * 1024);
  r.Integer("max_clients", &c.max_clients, 1, 4096);
  r.Finish();
}

void ReadOmni(TableReader& r, OmniCalibration& o, std::vector<std::string>* errors,
              const std::string& prefix) {
  r.Integer("image_width_px", &o.image_width_px, 16, 16384);
  r.Integer("image_height_px", &o.image_height_px, 16, 16384);
  r.Real("center_x_px", &o.center_x_px, 0.0, 16384.0);
  r.Real("center_y_px", &o.center_y_px, 0.0, 16384.0);
  r.Real("inner_radius_px", &o.inner_radius_px, 0.0, 16384.0);
  r.Real("outer_radius_px", &o.outer_radius_px, 0.0, 16384.0, true);
  r.Real("min_elevation_rad", &o.min_elevation_rad, -1.5707963267948966, 1.5707963267948966);
  r.Real("max_elevation_rad", &o.max_elevation_rad, -1.5707963267948966, 1.5707963267948966);
  r.Real("mirror_height_m", &o.mirror_height_m, 0.0, 5.0, true);
  r.Enum<OmniCalibration::MirrorModel>("model", &o.model,
                                       {{"equiangular", OmniCalibration::MirrorModel::kEquiangular},
                                        {"polynomial", OmniCalibration::MirrorModel::kPolynomial}});
  r.RealArray3("poly", &o.poly);
  r.Bool("radius_grows_with_elevation", &o.radius_grows_with_elevation);
  r.Real("nose_image_angle_rad", &o.nose_image_angle_rad, -6.3, 6.3);
  r.Integer("image_direction", &o.image_direction, -1, 1);
  r.Finish();
  if (o.image_direction == 0) errors->push_back(prefix + "image_direction: must be -1 or 1");
  // The calibration's own cross-field checks (radii ordered and inside the image, ...).
  if (Status s = o.Validate(); !s.ok()) errors->push_back(prefix + s.message());
}

void ReadCamera(TableReader& r, CameraConfig& c, std::vector<std::string>* errors) {
  r.Enum<CameraConfig::Driver>(
      "driver", &c.driver,
      {{"v4l2", CameraConfig::Driver::kV4l2}, {"sim", CameraConfig::Driver::kSim}});
  r.String("device", &c.device, false);
  r.Integer("width_px", &c.width_px, 16, 16384);
  r.Integer("height_px", &c.height_px, 16, 16384);
  r.Real("fps", &c.fps, 0.0, 240.0, true);
  r.Integer("stale_timeout_ms", &c.stale_timeout_ms, 10, 60000);
  const toml::table* omni = r.Table("omni");
  r.Finish();
  TableReader o(omni, "camera.omni", errors);
  ReadOmni(o, c.omni, errors, "[camera.omni] ");
  if (c.omni.image_width_px != c.width_px || c.omni.image_height_px != c.height_px) {
    errors->push_back("[camera.omni] image_width_px/image_height_px (" +
                      std::to_string(c.omni.image_width_px) + "x" +
                      std::to_string(c.omni.image_height_px) +
                      ") must match [camera] width_px/height_px (" + std::to_string(c.width_px) +
                      "x" + std::to_string(c.height_px) + ")");
  }
}

void ReadStereo(TableReader& r, StereoConfig& c, std::vector<std::string>* errors) {
  r.Bool("enabled", &c.enabled);
  r.String("left_device", &c.left_device, false);
  r.String("right_device", &c.right_device, false);
  r.Integer("width_px", &c.width_px, 16, 8192);
  r.Integer("height_px", &c.height_px, 16, 8192);
  r.Real("fps", &c.fps, 0.0, 240.0, true);
  r.Real("baseline_m", &c.baseline_m, 0.0, 2.0, true);
  r.Real("focal_length_px", &c.focal_length_px, 0.0, 100000.0, true);
  r.Real("mount_height_m", &c.mount_height_m, 0.0, 3.0, true);
  r.Real("mount_forward_m", &c.mount_forward_m, -2.0, 2.0);
  r.Real("tilt_rad", &c.tilt_rad, -1.5, 1.5);
  r.Integer("num_disparities", &c.num_disparities, 16, 512);
  r.Integer("block_size", &c.block_size, 3, 51);
  r.Real("max_range_m", &c.max_range_m, 0.0, 50.0, true);
  r.Real("grid_cell_m", &c.grid_cell_m, 0.005, 1.0);
  r.Real("grid_size_m", &c.grid_size_m, 0.5, 50.0);
  r.Real("grid_decay_s", &c.grid_decay_s, 0.0, 600.0, true);
  r.Integer("max_skew_ms", &c.max_skew_ms, 0, 1000);
  r.Finish();
  if (c.num_disparities % 16 != 0)
    errors->push_back("[stereo] num_disparities = " + std::to_string(c.num_disparities) +
                      ": must be a multiple of 16");
  if (c.block_size % 2 == 0)
    errors->push_back("[stereo] block_size = " + std::to_string(c.block_size) + ": must be odd");
  if (c.grid_cell_m * 4 > c.grid_size_m)
    errors->push_back("[stereo] grid_size_m must be at least 4 cells (grid_cell_m)");
}

void ReadCan(TableReader& r, CanConfig& c, std::vector<std::string>* errors) {
  r.Enum<CanConfig::Driver>(
      "driver", &c.driver,
      {{"socketcan", CanConfig::Driver::kSocketCan}, {"sim", CanConfig::Driver::kSim}});
  r.String("interface", &c.interface, false);
  r.Integer("master_node_id", &c.master_node_id, 1, 127);
  r.Integer("left_node_id", &c.left_node_id, 1, 127);
  r.Integer("right_node_id", &c.right_node_id, 1, 127);
  r.Integer("head_node_id", &c.head_node_id, 0, 127);
  r.Integer("sync_period_ms", &c.sync_period_ms, 1, 1000);
  r.Integer("heartbeat_period_ms", &c.heartbeat_period_ms, 10, 10000);
  r.Integer("drive_heartbeat_timeout_ms", &c.drive_heartbeat_timeout_ms, 20, 60000);
  r.Integer("cmd_timeout_ms", &c.cmd_timeout_ms, 10, 10000);
  r.Integer("drive_heartbeat_period_ms", &c.drive_heartbeat_period_ms, 10, 10000);
  r.Integer("drive_lost_timeout_ms", &c.drive_lost_timeout_ms, 20, 60000);
  r.Integer("odometry_timeout_ms", &c.odometry_timeout_ms, 5, 10000);
  r.Integer("sdo_timeout_ms", &c.sdo_timeout_ms, 5, 10000);
  r.Integer("boot_timeout_ms", &c.boot_timeout_ms, 10, 60000);
  r.Integer("start_timeout_ms", &c.start_timeout_ms, 10, 60000);
  r.Real("wheel_radius_m", &c.wheel_radius_m, 0.0, 1.0, true);
  r.Real("track_width_m", &c.track_width_m, 0.0, 5.0, true);
  r.Integer("counts_per_rev", &c.counts_per_rev, 1, int64_t{1} << 30);
  r.Bool("left_inverted", &c.left_inverted);
  r.Bool("right_inverted", &c.right_inverted);
  r.Real("max_wheel_speed_mps", &c.max_wheel_speed_mps, 0.0, 10.0, true);
  r.Real("accel_mps2", &c.accel_mps2, 0.0, 50.0, true);
  r.Finish();
  const std::set<int> ids = {c.master_node_id, c.left_node_id, c.right_node_id};
  if (ids.size() != 3 || (c.head_node_id != 0 && ids.count(c.head_node_id)))
    errors->push_back(
        "[can] master_node_id, left_node_id, right_node_id, head_node_id must differ");
  if (c.drive_heartbeat_timeout_ms <= c.heartbeat_period_ms)
    errors->push_back(
        "[can] drive_heartbeat_timeout_ms must be longer than heartbeat_period_ms (else the "
        "drives fault on a healthy bus)");
  if (c.drive_lost_timeout_ms <= c.drive_heartbeat_period_ms)
    errors->push_back(
        "[can] drive_lost_timeout_ms must be longer than drive_heartbeat_period_ms (else a "
        "healthy drive reads as lost)");
  if (c.odometry_timeout_ms <= c.sync_period_ms)
    errors->push_back(
        "[can] odometry_timeout_ms must be longer than sync_period_ms (the odometry arrives "
        "once per SYNC)");
}

void ReadNav(TableReader& r, NavConfig& c, std::vector<std::string>* errors) {
  r.Real("max_speed_mps", &c.max_speed_mps, 0.0, 5.0, true);
  r.Real("max_turn_rate_radps", &c.max_turn_rate_radps, 0.0, 10.0, true);
  r.Real("match_ratio", &c.match_ratio, 0.0, 1.0, true);
  r.Real("localize_ratio", &c.localize_ratio, 0.0, 1.0, true);
  r.Integer("min_positive_matches", &c.min_positive_matches, 1, 100000);
  r.Real("odometry_bound_m", &c.odometry_bound_m, 0.0, 10.0, true);
  r.Real("align_tolerance_rad", &c.align_tolerance_rad, 0.0, 3.2, true);
  r.Real("obstacle_wait_s", &c.obstacle_wait_s, 0.0, 600.0);
  r.Real("obstacle_follow_s", &c.obstacle_follow_s, 0.0, 600.0, true);
  r.Real("obstacle_leash_m", &c.obstacle_leash_m, 0.0, 100.0);
  r.Real("obstacle_stop_distance_m", &c.obstacle_stop_distance_m, 0.0, 10.0, true);
  r.Real("homing_error_enter", &c.homing_error_enter, 0.0, 10.0, true);
  r.Real("homing_error_exit", &c.homing_error_exit, 0.0, 10.0, true);
  r.Real("homing_error_refine", &c.homing_error_refine, 0.0, 10.0);
  r.Real("homing_refine_s", &c.homing_refine_s, 0.0, 600.0);
  r.Integer("homing_average_frames", &c.homing_average_frames, 1, kMaxHomingAverageFrames);
  r.Bool("homing_average_vectors", &c.homing_average_vectors);
  r.Real("homing_fail_s", &c.homing_fail_s, 0.0, 600.0, true);
  r.Integer("homing_min_matches", &c.homing_min_matches, 1, 100000);
  r.Integer("homing_weak_view_min_matches", &c.homing_weak_view_min_matches, 0, 100000);
  r.Real("homing_weak_view_odometry_m", &c.homing_weak_view_odometry_m, 0.0, 10.0);
  r.Real("homing_plateau_after_s", &c.homing_plateau_after_s, 0.0, 600.0);
  r.Integer("homing_plateau_frames", &c.homing_plateau_frames, 2, kMaxHomingAverageFrames);
  r.Integer("homing_plateau_max_reference_matches", &c.homing_plateau_max_reference_matches, 0,
            100000);
  r.Real("side_limit_speed_mps", &c.side_limit_speed_mps, 0.0, 10.0);
  r.Real("side_limit_hold_s", &c.side_limit_hold_s, 0.0, 600.0);
  r.Real("k_alpha", &c.k_alpha, -100.0, 0.0);
  r.Real("gain_alpha", &c.gain_alpha, 0.0, 100.0, true);
  r.Real("min_waypoint_score", &c.min_waypoint_score, 0.0, 100.0);
  r.Real("homing_speed_gain", &c.homing_speed_gain, 0.0, 10.0, true);
  r.Real("homing_max_speed_mps", &c.homing_max_speed_mps, 0.0, 5.0, true);
  r.Real("homing_min_speed_mps", &c.homing_min_speed_mps, 0.0, 5.0);
  r.Real("final_heading_tolerance_rad", &c.final_heading_tolerance_rad, 0.0, 3.2, true);
  r.Finish();
  if (c.homing_error_exit < c.homing_error_enter)
    errors->push_back("[nav] homing_error_exit must be >= homing_error_enter (hysteresis)");
  if (c.homing_error_refine > c.homing_error_enter)
    errors->push_back("[nav] homing_error_refine must be <= homing_error_enter");
  if (c.k_alpha >= 0.0) errors->push_back("[nav] k_alpha: must be < 0 (Eq. 4)");
  if (c.homing_weak_view_min_matches >= c.homing_min_matches)
    errors->push_back("[nav] homing_weak_view_min_matches must be < homing_min_matches (0: off)");
  if (c.homing_min_speed_mps > c.homing_max_speed_mps)
    errors->push_back("[nav] homing_min_speed_mps must be <= homing_max_speed_mps");
}

void ReadSim(TableReader& r, SimConfig& c, const std::string& base_dir) {
  std::string world;
  r.String("world", &world, false);
  if (!world.empty()) c.world_path = ResolveDataPath(world, base_dir);
  int64_t seed = static_cast<int64_t>(c.seed);
  r.Integer("seed", &seed, 0, std::numeric_limits<int64_t>::max());
  c.seed = static_cast<uint64_t>(seed);
  r.Real("speed_up", &c.speed_up, 0.0, 10000.0);
  r.Bool("lockstep", &c.lockstep);
  r.Enum<SimConfig::Lighting>("lighting", &c.lighting,
                              {{"day", SimConfig::Lighting::kDay},
                               {"night", SimConfig::Lighting::kNight},
                               {"cycle", SimConfig::Lighting::kCycle}});
  r.Real("lighting_cycle_s", &c.lighting_cycle_s, 1.0, 1e7);
  r.Integer("people", &c.people, -1, 64);
  r.Finish();
}

std::string DirName(const std::string& path) {
  const auto slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

}  // namespace

std::string InstalledDataDir() {
  return OMNINAV_DATADIR;
}

std::string ResolveDataPath(const std::string& path, const std::string& base_dir) {
  if (path.empty() || path[0] == '/') return path;
  const std::string local = (base_dir.empty() ? std::string(".") : base_dir) + "/" + path;
  if (Exists(local)) return local;
  const std::string installed = InstalledDataDir() + "/" + path;
  if (Exists(installed)) return installed;
  return local;
}

Result<Config> ParseConfig(std::string_view text, std::string_view source_name,
                           const std::string& base_dir) {
  const std::string src(source_name);
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    return Status::Invalid(src + ":" + std::to_string(e.source().begin.line) + ":" +
                           std::to_string(e.source().begin.column) + ": " +
                           std::string(e.description()));
  } catch (const std::exception& e) {
    return Status::Invalid(src + ": " + e.what());
  }

  Config c;
  std::vector<std::string> errors;
  try {
    TableReader top(&root, "", &errors);
    const toml::table* daemon = top.Table("daemon");
    const toml::table* camera = top.Table("camera");
    const toml::table* stereo = top.Table("stereo");
    const toml::table* can = top.Table("can");
    const toml::table* nav = top.Table("nav");
    const toml::table* sim = top.Table("sim");
    top.Finish();
    TableReader rd(daemon, "daemon", &errors);
    ReadDaemon(rd, c.daemon);
    TableReader rc(camera, "camera", &errors);
    ReadCamera(rc, c.camera, &errors);
    TableReader rs(stereo, "stereo", &errors);
    ReadStereo(rs, c.stereo, &errors);
    TableReader rcan(can, "can", &errors);
    ReadCan(rcan, c.can, &errors);
    TableReader rn(nav, "nav", &errors);
    ReadNav(rn, c.nav, &errors);
    TableReader rsim(sim, "sim", &errors);
    ReadSim(rsim, c.sim, base_dir);

    const bool sim_camera = c.camera.driver == CameraConfig::Driver::kSim;
    const bool sim_can = c.can.driver == CanConfig::Driver::kSim;
    if (sim_camera != sim_can)
      errors.push_back(
          "[camera] driver and [can] driver must both be \"sim\" or both be real hardware");
    if (sim_camera && c.sim.world_path.empty())
      errors.push_back("[sim] world: required when the drivers are \"sim\"");
  } catch (const std::exception& e) {
    errors.push_back(e.what());
  }
  if (!errors.empty()) {
    std::string msg;
    for (const auto& e : errors) msg += (msg.empty() ? "" : "\n") + src + ": " + e;
    return Status::Invalid(msg);
  }
  c.source_path = src;
  return c;
}

Result<Config> LoadConfig(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::FromErrno(errno, "cannot open config " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status::FromErrno(EIO, "cannot read config " + path);
  return ParseConfig(ss.str(), path, DirName(path));
}

const char* ToString(CameraConfig::Driver d) {
  return d == CameraConfig::Driver::kSim ? "sim" : "v4l2";
}
const char* ToString(CanConfig::Driver d) {
  return d == CanConfig::Driver::kSim ? "sim" : "socketcan";
}
const char* ToString(SimConfig::Lighting l) {
  switch (l) {
    case SimConfig::Lighting::kDay:
      return "day";
    case SimConfig::Lighting::kNight:
      return "night";
    case SimConfig::Lighting::kCycle:
      return "cycle";
  }
  return "day";
}

}  // namespace omninav
