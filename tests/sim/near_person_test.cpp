// The stereo head sees a person standing close in front of the robot: the obstacle grid holds
// cells at the person from 1 m down to where the person's disc touches the robot's. (SGBM's near
// limit, 0.30 m from the simulated 160 px pair, is not modelled by the simulations: see
// daemon/services/sim_stereo_mount.h.) A person beyond the stereo range is not in the grid.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "daemon/bench/roam_robot.h"
#include "nav/obstacle/path_queries.h"

namespace omninav::roam {
namespace {

std::string World() {
  const char* src = std::getenv("OMNINAV_SOURCE_DIR");
  return std::string(src ? src : ".") + "/etc/worlds/small.json";
}

// Cells at a person standing `d` m straight ahead of the robot's centre after three frames.
int CellsAtPersonAhead(double d) {
  RobotOptions o;
  o.people = 0;
  auto r = RoamRobot::Create(World(), o);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  if (!r.ok()) return -1;
  RoamRobot& robot = **r;
  const sim::Pose2D p = robot.true_pose();
  robot.set_standing_people(
      {{p.x_m + d * std::cos(p.heading_rad), p.y_m + d * std::sin(p.heading_rad)}});
  for (int i = 0; i < 3; ++i) {
    robot.Tick();
    EXPECT_TRUE(robot.CaptureStereo(0.0).ok());
  }
  // The odometry frame starts at the robot's pose: the person's centre is (d, 0) there.
  return obstacle::OccupiedCellsInDisc(robot.obstacles(), d, 0.0,
                                       robot.world().people.radius_m + 0.05);
}

TEST(NearPerson, APersonInFrontIsInTheGridDownToTheRobotsFront) {
  // 0.5 m: the discs (0.25 + 0.22) nearly touch.
  for (double d : {1.0, 0.8, 0.65, 0.55, 0.5})
    EXPECT_GT(CellsAtPersonAhead(d), 0) << "person " << d << " m ahead not in the grid";
}

TEST(NearPerson, APersonBeyondTheStereoRangeIsNot) {
  EXPECT_EQ(CellsAtPersonAhead(5.0), 0);
}

}  // namespace
}  // namespace omninav::roam
