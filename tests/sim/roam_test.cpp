// Teach-and-roam end to end on the small world: the route is taught, targets are reached within
// 10 cm of the taught pose, nothing is hit, and the same seed gives the same run.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "daemon/bench/roam_mission.h"

namespace omninav::roam {
namespace {

std::string World() {
  const char* src = std::getenv("OMNINAV_SOURCE_DIR");
  return std::string(src ? src : ".") + "/etc/worlds/small.json";
}

std::vector<TargetResult> RunOnce(uint64_t seed, int targets, size_t* nodes) {
  RobotOptions ro;
  ro.seed = seed;
  auto robot = RoamRobot::Create(World(), ro);
  EXPECT_TRUE(robot.ok()) << robot.status().message();
  if (!robot.ok()) return {};
  MissionOptions mo;
  mo.seed = seed;
  mo.targets = targets;
  mo.light_period_s = 30;
  auto m = RoamMission::Create(std::move(*robot), mo);
  EXPECT_TRUE(m.ok());
  if (!m.ok()) return {};
  EXPECT_TRUE((*m)->Teach().ok());
  *nodes = (*m)->nodes().size();
  for (int i = 0; i < targets; ++i) (*m)->RunTarget();
  EXPECT_EQ((*m)->robot().collisions(), 0);
  EXPECT_EQ((*m)->robot().people_contacts(), 0);
  return (*m)->results();
}

TEST(SimRoam, ReachesTargetsAndIsDeterministic) {
  size_t n1 = 0, n2 = 0;
  const auto a = RunOnce(3, 4, &n1);
  const auto b = RunOnce(3, 4, &n2);
  EXPECT_EQ(n1, 6u);  // small.json: 6 route points, none revisited
  EXPECT_EQ(n1, n2);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(a[i].reached) << "target " << i << " node " << a[i].node << ": " << a[i].outcome
                              << " " << a[i].error_cm << " cm";
    EXPECT_EQ(a[i].node, b[i].node);
    EXPECT_EQ(a[i].outcome, b[i].outcome);
    EXPECT_DOUBLE_EQ(a[i].error_cm, b[i].error_cm);
    EXPECT_DOUBLE_EQ(a[i].end_s, b[i].end_s);
  }
}

}  // namespace
}  // namespace omninav::roam
