// Who caused a contact between the robot and a blind walker (RoamRobot::RobotCaused): the robot
// when it drove into the person, not when the person walked into it.
#include <gtest/gtest.h>

#include <cmath>

#include "daemon/bench/roam_robot.h"

namespace omninav::roam {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(ContactRule, DrivingIntoSomeoneAheadIsTheRobotsWhateverThePersonDoes) {
  EXPECT_TRUE(RoamRobot::RobotCaused(0.2, 0.0, 0.0));          // a person standing in the way
  EXPECT_TRUE(RoamRobot::RobotCaused(0.2, 0.7, 10 * kDeg));    // head-on: the robot must stop
  EXPECT_TRUE(RoamRobot::RobotCaused(0.1, -0.3, -25 * kDeg));  // catching up from behind
}

TEST(ContactRule, AWalkerComingInFromTheSideFasterThanTheRobotApproachedIsTheWalkers) {
  // Session 11, apartment seed 5: the robot at 0.36 m/s, the person at -77 deg closing 0.45 m/s.
  EXPECT_FALSE(RoamRobot::RobotCaused(0.08, 0.45, -77 * kDeg));
  EXPECT_FALSE(RoamRobot::RobotCaused(0.13, 0.69, 71 * kDeg));
  // ... but not when the robot closed the gap faster (it turned into a slow or standing person).
  EXPECT_TRUE(RoamRobot::RobotCaused(0.15, 0.10, 60 * kDeg));
  EXPECT_TRUE(RoamRobot::RobotCaused(0.15, 0.0, 80 * kDeg));
}

TEST(ContactRule, AStandingOrCreepingRobotCausesNothing) {
  EXPECT_FALSE(RoamRobot::RobotCaused(0.0, 0.7, 0.0));
  EXPECT_FALSE(RoamRobot::RobotCaused(0.04, 0.0, 0.0));  // homing settles at a few mm/s
}

}  // namespace
}  // namespace omninav::roam
