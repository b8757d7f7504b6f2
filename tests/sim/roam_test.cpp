// Teach-and-roam end to end on the small world: the route is taught, targets are reached within
// 10 cm of the taught pose, the robot hits nothing, and the same seed gives the same run (the
// issue's determinism requirement: the whole trajectory and every phase change, not only the
// summary). Two targets, so that two complete runs fit a CI budget.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

#include "daemon/bench/roam_mission.h"

namespace omninav::roam {
namespace {

constexpr uint64_t kSeed = 4;
constexpr int kTargets = 2;

std::string World() {
  const char* src = std::getenv("OMNINAV_SOURCE_DIR");
  return std::string(src ? src : ".") + "/etc/worlds/small.json";
}

struct RoamRun {
  size_t nodes = 0;
  std::vector<TargetResult> results;
  std::vector<TrajPoint> trajectory;
  std::vector<PhaseSample> phases;
  int collisions = -1, people_contacts = -1, people_touches = -1;
  std::string contact_log;  // one line per contact: time, place, speeds, phase
  double cpu_split_s = 0, cpu_vision_s = 0, cpu_can_s = 0;  // RoamMission's CPU split
  double process_cpu_s = 0;                                 // the whole RunOnce
};

double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

RoamRun RunOnce(uint64_t seed, int targets, int max_nodes = -1) {
  RoamRun run;
  const double cpu0 = ProcessCpuSeconds();
  RobotOptions ro;
  ro.seed = seed;
  auto robot = RoamRobot::Create(World(), ro);
  EXPECT_TRUE(robot.ok()) << robot.status().message();
  if (!robot.ok()) return run;
  MissionOptions mo;
  mo.seed = seed;
  mo.targets = targets;
  mo.light_period_s = 30;
  mo.max_nodes = max_nodes;
  auto m = RoamMission::Create(std::move(*robot), mo);
  EXPECT_TRUE(m.ok());
  if (!m.ok()) return run;
  const Status taught = (*m)->Teach();
  EXPECT_TRUE(taught.ok()) << taught.message();
  run.nodes = (*m)->nodes().size();
  for (int i = 0; i < targets; ++i) (*m)->RunTarget();
  run.results = (*m)->results();
  run.trajectory = (*m)->trajectory();
  run.phases = (*m)->phases();
  run.collisions = (*m)->robot().collisions();
  run.people_contacts = (*m)->robot().people_contacts();
  run.people_touches = (*m)->robot().people_touches();
  for (const auto& c : (*m)->robot().contacts()) {  // shown when a contact check fails
    std::string phase;
    for (const PhaseSample& p : run.phases)
      if (p.t_s <= c.t_s) phase = p.phase;
    char line[200];
    std::snprintf(line, sizeof line,
                  "  %s at %.2f s, robot (%.2f, %.2f) %.2f m/s, %.2f toward, %s\n",
                  c.person ? "person" : "wall", c.t_s, c.x_m, c.y_m, c.robot_speed_mps,
                  c.toward_mps, phase.c_str());
    run.contact_log += line;
  }
  const RoamMission& rm = **m;
  run.cpu_vision_s = rm.cpu_vision_s;
  run.cpu_can_s = rm.cpu_can_s;
  run.cpu_split_s = rm.cpu_vision_s + rm.cpu_stereo_s + rm.cpu_can_s + rm.cpu_step_s;
  run.process_cpu_s = ProcessCpuSeconds() - cpu0;
  return run;
}

TEST(SimRoam, ReachesTargetsAndIsDeterministic) {
  const RoamRun a = RunOnce(kSeed, kTargets);
  const RoamRun b = RunOnce(kSeed, kTargets);
  EXPECT_EQ(a.nodes, 6u);  // small.json: 6 route points, none revisited
  EXPECT_EQ(a.collisions, 0) << a.contact_log;
  EXPECT_EQ(a.people_contacts, 0) << a.contact_log;  // robot-caused (walkers bumping it are apart)
  ASSERT_EQ(a.results.size(), static_cast<size_t>(kTargets));
  for (const TargetResult& r : a.results) {
    std::printf("target %d node %u: %s, %.1f cm, %.1f deg, %.1f-%.1f s, %d relocalizations\n",
                r.index, r.node, r.outcome.c_str(), r.error_cm, r.heading_err_deg, r.start_s,
                r.end_s, r.relocalizations);
    std::string log;  // the target's phase changes, shown if it was not reached
    for (const PhaseSample& p : a.phases) {
      if (p.t_s >= r.start_s && p.t_s <= r.end_s)
        log += " " + std::to_string(p.t_s) + " " + p.phase;
    }
    EXPECT_TRUE(r.reached) << "target " << r.index << " node " << r.node << ": " << r.outcome << " "
                           << r.error_cm << " cm; phases:" << log;
  }
  // Same seed, same run: bit-identical results, trajectory and phase log.
  EXPECT_EQ(a.nodes, b.nodes);
  EXPECT_EQ(a.collisions, b.collisions);
  EXPECT_EQ(a.people_contacts, b.people_contacts);
  EXPECT_EQ(a.people_touches, b.people_touches);
  ASSERT_EQ(a.results.size(), b.results.size());
  for (size_t i = 0; i < a.results.size(); ++i) {
    EXPECT_EQ(a.results[i].node, b.results[i].node);
    EXPECT_EQ(a.results[i].outcome, b.results[i].outcome);
    EXPECT_EQ(a.results[i].light, b.results[i].light);
    EXPECT_EQ(a.results[i].error_cm, b.results[i].error_cm);
    EXPECT_EQ(a.results[i].heading_err_deg, b.results[i].heading_err_deg);
    EXPECT_EQ(a.results[i].end_s, b.results[i].end_s);
    EXPECT_EQ(a.results[i].relocalizations, b.results[i].relocalizations);
  }
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (size_t i = 0; i < a.trajectory.size(); ++i) {
    ASSERT_EQ(a.trajectory[i].x, b.trajectory[i].x) << "trajectory point " << i;
    ASSERT_EQ(a.trajectory[i].y, b.trajectory[i].y) << "trajectory point " << i;
  }
  ASSERT_EQ(a.phases.size(), b.phases.size());
  for (size_t i = 0; i < a.phases.size(); ++i) {
    EXPECT_EQ(a.phases[i].phase, b.phases[i].phase) << "phase change " << i;
    EXPECT_EQ(a.phases[i].t_s, b.phases[i].t_s) << "phase change " << i;
  }
}

// The seed reaches the wheel slip, encoder noise and people: a different seed gives a different
// run, so the comparison above is not trivially true. Cheap: teaching of two route points only.
TEST(SimRoam, OtherSeedGivesOtherRun) {
  const RoamRun a = RunOnce(kSeed, 0, 2);
  const RoamRun b = RunOnce(kSeed + 1, 0, 2);
  ASSERT_FALSE(a.trajectory.empty());
  ASSERT_FALSE(b.trajectory.empty());
  bool differs = a.trajectory.size() != b.trajectory.size();
  for (size_t i = 0; !differs && i < a.trajectory.size(); ++i)
    differs = a.trajectory[i].x != b.trajectory[i].x || a.trajectory[i].y != b.trajectory[i].y;
  EXPECT_TRUE(differs);
  // The CPU split is measured: teaching renders the validation views and ticks the CAN bus, and
  // the parts cannot add up to more than the process used.
  EXPECT_GT(a.cpu_vision_s, 0);
  EXPECT_GT(a.cpu_can_s, 0);
  EXPECT_LE(a.cpu_split_s, a.process_cpu_s);
}
}  // namespace
}  // namespace omninav::roam
