// Who caused a contact between the robot and a blind walker (RoamRobot::RobotCaused): the robot
// when it drove into the person, not when the person walked into it.
#include <gtest/gtest.h>

#include <cmath>

#include "daemon/bench/roam_robot.h"

namespace omninav::roam {
namespace {

constexpr double kDeg = M_PI / 180.0;
using Gap = RoamRobot::GapClosed;

double Dist(sim::Vec2 a, sim::Vec2 b) {
  return std::hypot(b.x - a.x, b.y - a.y);
}

TEST(ContactRule, TheSharesOfTheGapAddUpToHowMuchItClosed) {
  const sim::Vec2 r0{0, 0}, r1{0.4, 0.1}, p0{1.2, 0.9}, p1{0.7, 0.4};
  const Gap g = RoamRobot::GapClosedBy(r0, r1, p0, p1);
  EXPECT_NEAR(g.robot_m + g.person_m, Dist(r0, p0) - Dist(r1, p1), 1e-12);
  EXPECT_GT(g.robot_m, 0);
  EXPECT_GT(g.person_m, 0);
  // Only one moves: it has all of it.
  const Gap still = RoamRobot::GapClosedBy(r0, r1, p0, p0);
  EXPECT_NEAR(still.person_m, 0, 1e-12);
  EXPECT_NEAR(still.robot_m, Dist(r0, p0) - Dist(r1, p0), 1e-12);
  // Walking away opens the gap: a negative share.
  EXPECT_LT(RoamRobot::GapClosedBy(r0, r0, p1, p0).person_m, 0);
}

TEST(ContactRule, DrivingIntoSomeoneAheadIsTheRobotsWhateverThePersonDoes) {
  EXPECT_TRUE(RoamRobot::RobotCaused(0.2, Gap{0.2, 0.0}, 0.0));          // standing in the way
  EXPECT_TRUE(RoamRobot::RobotCaused(0.2, Gap{0.2, 0.7}, 10 * kDeg));    // head-on: it must stop
  EXPECT_TRUE(RoamRobot::RobotCaused(0.1, Gap{0.1, -0.3}, -25 * kDeg));  // catching up
}

TEST(ContactRule, DrivingPastSomeoneStandingBesideThePathIsTheRobots) {
  // The robot drives 0.4 m along +x past a person standing 0.42 m to the side of its path.
  const sim::Vec2 r0{0, 0}, r1{0.4, 0}, person{0.6, 0.42};
  ASSERT_LT(Dist(r1, person), 0.47);  // discs of 0.25 + 0.22 m overlap
  const Gap g = RoamRobot::GapClosedBy(r0, r1, person, person);
  const double bearing = std::atan2(person.y - r1.y, person.x - r1.x);
  EXPECT_GT(bearing, 60 * kDeg);  // beside, outside the stereo view
  EXPECT_TRUE(RoamRobot::RobotCaused(0.4 * std::cos(bearing), g, bearing));
}

TEST(ContactRule, DrivingOffIntoSomeoneWhoWalkedThroughTheStandingRobotIsTheRobots) {
  // Session 18, apartment seed 1, t = 2995.3 s: the walker walked through the standing robot,
  // stopped just clear of it on its left, and the robot drove off into them.
  const sim::Vec2 r0{0, 0}, r1{0.05, 0}, p0{0.05, 0.44}, p1{0.10, 0.46};
  ASSERT_LT(Dist(r1, p1), 0.47);
  const Gap g = RoamRobot::GapClosedBy(r0, r1, p0, p1);
  EXPECT_LT(g.person_m, 0);  // the walker was stepping away
  EXPECT_TRUE(RoamRobot::RobotCaused(0.05, g, std::atan2(p1.y, p1.x - r1.x)));
}

TEST(ContactRule, AWalkerWhoOvertakesAndCutsInBesideTheRobotIsTheWalkers) {
  // Session 18, hall seed 1, t = 1159.2 s (the walkers' schedule replayed): the robot drove -x
  // at 0.40 m/s; a walker came up from behind on its left at 0.7 m/s, converging, and stopped
  // just as the discs met, 68 deg off the heading. At that moment the person's radial speed was
  // -0.05 m/s and the robot's 0.15 m/s, so the instant rule blamed the robot; over the last
  // second the walker closed the gap and the robot, driving on, opened it.
  const sim::Vec2 r0{3.02, 4.99}, r1{2.62, 4.99}, p0{3.25, 4.34}, p1{2.57, 4.52};
  ASSERT_LT(Dist(r1, p1), 0.475);
  const Gap g = RoamRobot::GapClosedBy(r0, r1, p0, p1);
  EXPECT_GT(g.person_m, g.robot_m);
  EXPECT_FALSE(RoamRobot::RobotCaused(0.15, g, 68 * kDeg));
  EXPECT_TRUE(RoamRobot::RobotCausedInstant(0.15, -0.05, 68 * kDeg));
}

TEST(ContactRule, AWalkerComingInFromTheSideFasterThanTheRobotApproachedIsTheWalkers) {
  // Session 11, apartment seed 5: the robot at 0.36 m/s, the person at -77 deg closing 0.45 m/s.
  EXPECT_FALSE(RoamRobot::RobotCaused(0.08, Gap{0.08, 0.45}, -77 * kDeg));
  EXPECT_FALSE(RoamRobot::RobotCausedInstant(0.08, 0.45, -77 * kDeg));
  // ... but not when the robot closed the gap more (it turned into a slow or standing person).
  EXPECT_TRUE(RoamRobot::RobotCaused(0.15, Gap{0.15, 0.10}, 60 * kDeg));
  EXPECT_TRUE(RoamRobot::RobotCaused(0.15, Gap{0.15, 0.0}, 80 * kDeg));
}

TEST(ContactRule, AStandingOrCreepingRobotCausesNothing) {
  EXPECT_FALSE(RoamRobot::RobotCaused(0.0, Gap{0.0, 0.7}, 0.0));
  EXPECT_FALSE(RoamRobot::RobotCaused(0.04, Gap{0.04, 0.0}, 0.0));  // homing settles at mm/s
  EXPECT_FALSE(RoamRobot::RobotCausedInstant(0.04, 0.0, 0.0));
}

}  // namespace
}  // namespace omninav::roam
