// `omninav-bench roam --world FILE [--targets N] [--people N] [--lighting day|night|cycle]
//  [--seed S] [--nodes N] [--light-period S] [--stereo-fps F] [--plateau-after S]
//  [--side-limit MPS] [--side-limit-hold S]
//  [--json FILE] [--out DIR]
//  [--db FILE] [--quiet] [--verbose] [--trace-homing] [--trace-motion FROM,TO]`
//
// Teach-and-roam, headless and deterministic: teaches the world's route (one node per route
// point, revisits within 0.3 m deduplicated, each node validated with the Eq. 3 score), then
// drives to N random nodes through the graph with people walking and the light switching between
// day and night every 60 simulated seconds. A target is reached when the state machine reports
// goal_reached (POSE_STABILIZATION success) with the TRUE pose within 10 cm of the node's taught
// pose. It runs the real modules in lockstep (roam_robot.h says why not the daemon).
//
// --json writes {"world","targets","reached","success_rate","collisions",
// "final_error_cm_p95","final_heading_deg_p95","sim_seconds","wall_seconds", ...}; --out writes
// roam_map.png (floor plan, nodes, every trajectory), roam_phases.png, roam_errors.png and
// roam_targets.csv.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>

#include "daemon/bench/args.h"
#include "daemon/bench/bench_command.h"
#include "daemon/bench/roam_mission.h"
#include "daemon/bench/roam_plots.h"

namespace omninav::bench {
namespace {

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(pos);
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

int RunRoam(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv,
                          {"world", "targets", "people", "lighting", "seed", "json", "nodes", "out",
                           "db", "light-period", "stereo-fps", "trace-motion", "plateau-after",
                           "side-limit", "side-limit-hold"},
                          {"quiet", "verbose", "trace-homing"});
  if (!args.ok()) {
    std::fprintf(stderr, "roam: %s\n", args.status().message().c_str());
    return 2;
  }
  if (!args->has("world")) {
    std::fprintf(stderr,
                 "usage: omninav-bench roam --world FILE [--targets N] [--people N] "
                 "[--lighting day|night|cycle] [--seed S] [--nodes N] [--light-period S] "
                 "[--stereo-fps F] [--trace-motion FROM,TO] [--plateau-after S] [--side-limit MPS] "
                 "[--side-limit-hold S] [--json FILE] [--out DIR] "
                 "[--db FILE] [--quiet] [--verbose] [--trace-homing]\n");
    return 2;
  }
  auto targets = args->integer("targets", 20);
  auto people = args->integer("people", -1);
  auto seed = args->integer("seed", 1);
  auto nodes = args->integer("nodes", -1);
  if (!targets.ok() || !people.ok() || !seed.ok() || !nodes.ok() || *targets < 0 || *seed < 0) {
    std::fprintf(stderr, "roam: --targets, --people, --seed and --nodes take integers >= 0\n");
    return 2;
  }
  roam::MissionOptions mo;
  const std::string lighting = args->str("lighting", "cycle");
  if (lighting == "day") {
    mo.lighting = roam::Lighting::kDay;
  } else if (lighting == "night") {
    mo.lighting = roam::Lighting::kNight;
  } else if (lighting == "cycle") {
    mo.lighting = roam::Lighting::kCycle;
  } else {
    std::fprintf(stderr, "roam: --lighting must be day, night or cycle, not \"%s\"\n",
                 lighting.c_str());
    return 2;
  }
  if (args->has("light-period")) {  // day <-> night every S simulated seconds (cycle)
    const auto period = args->num("light-period", 0);
    if (!period.ok() || !(*period > 0) || !std::isfinite(*period)) {
      std::fprintf(stderr, "roam: --light-period takes seconds > 0, not \"%s\"\n",
                   args->str("light-period").c_str());
      return 2;
    }
    mo.light_period_s = *period;
  }
  // A finite number >= 0 for an optional flag, into *out; false (after saying why) otherwise.
  auto non_negative = [&](const char* flag, const char* unit, double* out) {
    if (!args->has(flag)) return true;
    const auto v = args->num(flag, 0);
    if (!v.ok() || !(*v >= 0) || !std::isfinite(*v)) {
      std::fprintf(stderr, "roam: --%s takes %s >= 0, not \"%s\"\n", flag, unit,
                   args->str(flag).c_str());
      return false;
    }
    *out = *v;
    return true;
  };
  // sm::Params::homing_plateau_after_s (0: off; default 20), side_limit_speed_mps (0: off) and
  // side_limit_hold_s.
  if (!non_negative("plateau-after", "seconds", &mo.plateau_after_s) ||
      !non_negative("side-limit", "m/s", &mo.side_limit_speed_mps) ||
      !non_negative("side-limit-hold", "seconds", &mo.side_limit_hold_s))
    return 2;
  mo.targets = static_cast<int>(*targets);
  mo.seed = static_cast<uint64_t>(*seed);
  mo.max_nodes = static_cast<int>(*nodes);
  mo.db_path = args->str("db");
  const bool quiet = args->has("quiet");

  roam::RobotOptions ro;
  ro.people = static_cast<int>(*people);
  ro.seed = mo.seed;
  if (args->has("stereo-fps")) {  // stereo frames a second (the robot's config: 10)
    const auto fps = args->num("stereo-fps", 0);
    if (!fps.ok() || !(*fps >= 1 && *fps <= 60)) {
      std::fprintf(stderr, "roam: --stereo-fps takes frames a second in [1, 60], not \"%s\"\n",
                   args->str("stereo-fps").c_str());
      return 2;
    }
    ro.stereo_period_s = 1.0 / *fps;
  }
  const std::string world_path = args->str("world");
  auto robot = roam::RoamRobot::Create(world_path, ro);
  if (!robot.ok()) {
    std::fprintf(stderr, "roam: %s\n", robot.status().message().c_str());
    return 1;
  }
  const std::string world_name = (*robot)->world().name;
  auto mission = roam::RoamMission::Create(std::move(*robot), mo);
  if (!mission.ok()) {
    std::fprintf(stderr, "roam: %s\n", mission.status().message().c_str());
    return 1;
  }
  roam::RoamMission& m = **mission;
  m.verbose = args->has("verbose");
  m.trace_homing = args->has("trace-homing");
  if (args->has("trace-motion")) {  // FROM,TO simulated seconds: one line a control cycle
    const auto window = args->list("trace-motion", 2, {});
    if (!window.ok() || !((*window)[1] > (*window)[0]) || !std::isfinite((*window)[0]) ||
        !std::isfinite((*window)[1])) {
      std::fprintf(stderr, "roam: --trace-motion takes FROM,TO simulated seconds, not \"%s\"\n",
                   args->str("trace-motion").c_str());
      return 2;
    }
    m.trace_motion_from_s = (*window)[0];
    m.trace_motion_to_s = (*window)[1];
  }
  m.log = [quiet](const std::string& line) {
    if (!quiet) std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  };
  const auto wall0 = std::chrono::steady_clock::now();
  // CPU time too: on the shared build machine wall time mostly measures the other jobs.
  const std::clock_t cpu0 = std::clock();
  std::printf("== teaching %s (%zu route points)\n", world_name.c_str(),
              m.robot().world().route.size());
  if (Status s = m.Teach(); !s.ok()) {
    std::fprintf(stderr, "roam: teaching failed: %s\n", s.message().c_str());
    return 1;
  }
  int poor = 0;
  for (const auto& n : m.nodes()) poor += n.scored && !n.score_ok;
  std::fflush(stdout);
  std::printf("== taught %zu nodes, %zu edges (%d poor waypoints) in %.0f s simulated\n",
              m.nodes().size(), m.edges().size(), poor, m.robot().sim_seconds());
  const double teach_sim_s = m.robot().sim_seconds();
  for (int i = 0; i < mo.targets; ++i) {
    const roam::TargetResult r = m.RunTarget();
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    std::printf(
        "target %3d/%d -> node %-3u %-6s %-18s error %5.1f cm %4.1f deg  %5.1f s  "
        "[%.0f s sim, %.0f s wall]\n",
        i + 1, mo.targets, r.node, r.light.c_str(), r.outcome.c_str(), r.error_cm,
        r.heading_err_deg, r.end_s - r.start_s, m.robot().sim_seconds(), wall);
    std::fflush(stdout);
  }
  std::printf(
      "== wall time: vision %.1f s, stereo %.1f s, CAN lockstep %.1f s, state machine + "
      "effects %.1f s\n",
      m.wall_vision_s, m.wall_stereo_s, m.wall_can_s, m.wall_step_s);
  std::printf(
      "== CPU time: vision %.1f s, stereo %.1f s, CAN lockstep %.1f s, state machine + "
      "effects %.1f s\n",
      m.cpu_vision_s, m.cpu_stereo_s, m.cpu_can_s, m.cpu_step_s);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double sim_s = m.robot().sim_seconds();
  const double cpu_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  int reached = 0;
  std::vector<double> err_cm, head_deg;
  for (const auto& r : m.results()) {
    reached += r.reached;
    if (r.goal_reported) {
      err_cm.push_back(r.error_cm);
      head_deg.push_back(r.heading_err_deg);
    }
  }
  const int collisions = m.robot().collisions() + m.robot().people_contacts();
  nlohmann::json j;
  j["world"] = world_name;
  j["world_file"] = world_path;
  j["seed"] = mo.seed;
  j["lighting"] = lighting;
  j["people"] = ro.people;
  j["nodes"] = m.nodes().size();
  j["poor_waypoints"] = poor;
  j["targets"] = mo.targets;
  j["reached"] = reached;
  j["success_rate"] = mo.targets > 0 ? static_cast<double>(reached) / mo.targets : 0.0;
  j["collisions"] = collisions;
  j["collisions_static"] = m.robot().collisions();
  j["collisions_people"] = m.robot().people_contacts();
  j["people_walked_into_robot"] = m.robot().people_touches();
  // For comparison with earlier runs: sessions 11-18's rule, from the velocities at the moment
  // of overlap only (RoamRobot::RobotCausedInstant), and the pre-session-11 count, every person
  // contact with the robot moving toward the person at 5 cm/s or more, whoever closed the gap.
  // collisions_people above uses RoamRobot::RobotCaused.
  j["collisions_people_instant_rule"] = m.robot().people_contacts_instant();
  j["people_contacts_robot_moving"] = m.robot().people_contacts_moving();
  j["final_error_cm_p95"] = Percentile(err_cm, 0.95);
  j["final_error_cm_p50"] = Percentile(err_cm, 0.5);
  j["final_heading_deg_p95"] = Percentile(head_deg, 0.95);
  j["sim_seconds"] = sim_s;
  j["teach_sim_seconds"] = teach_sim_s;
  j["wall_seconds"] = wall_s;
  j["speed_vs_real_time"] = wall_s > 0 ? sim_s / wall_s : 0.0;
  j["cpu_seconds"] = cpu_s;
  j["speed_vs_cpu_time"] = cpu_s > 0 ? sim_s / cpu_s : 0.0;
  j["side_limited_seconds"] = m.side_limited_s;
  j["cpu_split_seconds"] = {{"vision", m.cpu_vision_s},
                            {"stereo", m.cpu_stereo_s},
                            {"can", m.cpu_can_s},
                            {"step", m.cpu_step_s}};
  nlohmann::json per = nlohmann::json::array();
  for (const auto& r : m.results())
    per.push_back({{"node", r.node},
                   {"outcome", r.outcome},
                   {"error_cm", r.error_cm},
                   {"heading_deg", r.heading_err_deg},
                   {"light", r.light},
                   {"seconds", r.end_s - r.start_s}});
  j["per_target"] = per;
  std::printf(
      "== %s: %d/%d reached (%.1f%%), collisions %d, final error p95 %.1f cm, heading "
      "p95 %.1f deg, %.0f s simulated in %.0f s wall (%.1fx real time), %.0f s CPU (%.1fx)\n",
      world_name.c_str(), reached, mo.targets, mo.targets > 0 ? 100.0 * reached / mo.targets : 0.0,
      collisions, Percentile(err_cm, 0.95), Percentile(head_deg, 0.95), sim_s, wall_s,
      wall_s > 0 ? sim_s / wall_s : 0.0, cpu_s, cpu_s > 0 ? sim_s / cpu_s : 0.0);
  if (args->has("json")) {
    std::ofstream f(args->str("json"));
    f << j.dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "roam: cannot write %s\n", args->str("json").c_str());
      return 1;
    }
  }
  if (args->has("out")) {
    if (Status s = roam::WritePlots(m, args->str("out")); !s.ok()) {
      std::fprintf(stderr, "roam: %s\n", s.message().c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace

OMNINAV_BENCH_COMMAND(roam, "teach the world's route, then roam to random nodes (headless sim)",
                      RunRoam);

}  // namespace omninav::bench
