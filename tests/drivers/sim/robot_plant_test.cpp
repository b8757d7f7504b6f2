#include "drivers/sim/robot_plant.h"

#include <gtest/gtest.h>

#include <cmath>

namespace omninav::sim {
namespace {

// A 20 m square room: nothing near the robot unless a test adds it.
World OpenWorld(const std::string& extra_walls = "") {
  auto w = ParseWorld(R"({"walls": [{"from": [-10, -10], "to": [10, -10]},
      {"from": [10, -10], "to": [10, 10]}, {"from": [10, 10], "to": [-10, 10]},
      {"from": [-10, 10], "to": [-10, -10]})" +
                          extra_walls + R"(], "start": [0, 0, 0]})",
                      "open.json");
  EXPECT_TRUE(w.ok()) << w.status().message();
  return std::move(w).value();
}

PlantOptions Instant() {
  PlantOptions o;
  o.max_wheel_accel_radps2 = 1e9;  // wheel speed reached within the first step
  return o;
}

TEST(RobotPlantTest, StraightLine) {
  const World w = OpenWorld();
  RobotPlant p(w, Instant(), {0, 0, 0});
  p.SetWheelVelocity(Wheel::kLeft, 5.0);
  p.SetWheelVelocity(Wheel::kRight, 5.0);
  p.Advance(2.0);
  EXPECT_NEAR(p.pose().x_m, 5.0 * 0.08 * 2.0, 1e-6);
  EXPECT_NEAR(p.pose().y_m, 0.0, 1e-12);
  EXPECT_NEAR(p.WheelPosition(Wheel::kLeft), 10.0, 1e-6);
  EXPECT_EQ(p.collision_count(), 0);
}

TEST(RobotPlantTest, CommandedArcEndsWhereTheEquationsSay) {
  const World w = OpenWorld();
  const Pose2D start{1.0, -2.0, 0.5};
  RobotPlant p(w, Instant(), start);
  const double wl = 4.0, wr = 6.0, r = 0.08, b = 0.40, t = 3.0;
  p.SetWheelVelocity(Wheel::kLeft, wl);
  p.SetWheelVelocity(Wheel::kRight, wr);
  p.Advance(t);
  const double v = r * (wl + wr) / 2, om = r * (wr - wl) / b;
  const double th = start.heading_rad + om * t;
  EXPECT_NEAR(p.pose().heading_rad, th, 1e-6);
  EXPECT_NEAR(p.pose().x_m, start.x_m + v / om * (std::sin(th) - std::sin(start.heading_rad)),
              1e-6);
  EXPECT_NEAR(p.pose().y_m, start.y_m - v / om * (std::cos(th) - std::cos(start.heading_rad)),
              1e-6);
  EXPECT_NEAR(p.linear_velocity_mps(), v, 1e-12);
  EXPECT_NEAR(p.angular_velocity_radps(), om, 1e-12);
}

TEST(RobotPlantTest, AccelerationLimitRampsWheelSpeed) {
  const World w = OpenWorld();
  PlantOptions o;
  o.max_wheel_accel_radps2 = 25.0;
  RobotPlant p(w, o, {0, 0, 0});
  p.SetWheelVelocity(Wheel::kLeft, 10.0);
  p.SetWheelVelocity(Wheel::kRight, 10.0);
  p.Advance(0.2);
  EXPECT_NEAR(p.WheelVelocity(Wheel::kLeft), 5.0, 1e-6);
  p.Advance(0.3);
  EXPECT_NEAR(p.WheelVelocity(Wheel::kRight), 10.0, 1e-6);
  // Shaft angle of the ramp (0.4 s to 10 rad/s) then 0.1 s cruising: 2 + 1 rad.
  EXPECT_NEAR(p.WheelPosition(Wheel::kLeft), 3.0, 1e-6);
  // Heading follows the shafts exactly without slip.
  EXPECT_NEAR(p.pose().x_m, 3.0 * o.wheel_radius_m, 1e-6);
}

TEST(RobotPlantTest, EncoderCountsOneTurn) {
  const World w = OpenWorld();
  RobotPlant p(w, Instant(), {0, 0, 0});
  p.SetWheelVelocity(Wheel::kLeft, 2 * kPi);
  p.SetWheelVelocity(Wheel::kRight, -2 * kPi);  // turning in place
  p.Advance(1.0);
  EXPECT_NEAR(static_cast<double>(p.EncoderCounts(Wheel::kLeft)), 4096, 1);
  EXPECT_NEAR(static_cast<double>(p.EncoderCounts(Wheel::kRight)), -4096, 1);
  EXPECT_NEAR(p.pose().x_m, 0, 1e-6);
}

TEST(RobotPlantTest, StopsAtAWallAndCountsOneCollision) {
  const World w = OpenWorld(R"(, {"from": [2, -1], "to": [2, 1]})");
  RobotPlant p(w, Instant(), {0, 0, 0});
  p.SetWheelVelocity(Wheel::kLeft, 10.0);
  p.SetWheelVelocity(Wheel::kRight, 10.0);
  p.Advance(5.0);  // 4 m of commands; the wall is 2 m away
  EXPECT_LT(p.pose().x_m, 2.0 - 0.25 + 1e-9);
  EXPECT_GT(p.pose().x_m, 2.0 - 0.25 - 0.01);  // stopped within one step of contact
  ASSERT_EQ(p.collision_count(), 1);
  EXPECT_EQ(p.collisions()[0].what, "wall 4");
  EXPECT_TRUE(p.in_contact());
  EXPECT_EQ(p.WheelVelocity(Wheel::kLeft), 0.0);  // stalled
  const double shaft = p.WheelPosition(Wheel::kLeft);
  p.Advance(1.0);
  EXPECT_NEAR(p.WheelPosition(Wheel::kLeft), shaft, 0.03);  // pushing does not turn the shafts
  EXPECT_EQ(p.collision_count(), 1);
  // Backing away works and ends the contact; driving in again is a second collision.
  p.SetWheelVelocity(Wheel::kLeft, -5.0);
  p.SetWheelVelocity(Wheel::kRight, -5.0);
  p.Advance(0.5);
  EXPECT_FALSE(p.in_contact());
  EXPECT_LT(p.pose().x_m, 1.6);
  p.SetWheelVelocity(Wheel::kLeft, 5.0);
  p.SetWheelVelocity(Wheel::kRight, 5.0);
  p.Advance(2.0);
  EXPECT_EQ(p.collision_count(), 2);
}

TEST(RobotPlantTest, BoxesAndPeopleAreObstacles) {
  auto w = ParseWorld(R"({"walls": [{"from": [-10, -10], "to": [10, -10]}],
      "boxes": [{"center": [0, 2], "size": [1, 1], "height": 0.7}], "start": [0, 0, 0]})",
                      "b.json");
  ASSERT_TRUE(w.ok()) << w.status().message();
  RobotPlant p(*w, Instant(), {0, 0, kPi / 2});
  p.SetWheelVelocity(Wheel::kLeft, 8.0);
  p.SetWheelVelocity(Wheel::kRight, 8.0);
  p.Advance(3.0);
  EXPECT_NEAR(p.pose().y_m, 1.5 - 0.25, 0.01);
  ASSERT_EQ(p.collision_count(), 1);
  EXPECT_EQ(p.collisions()[0].what, "box 0");

  RobotPlant q(*w, Instant(), {3, 0, 0});
  q.Advance(0.1);
  q.SetPeople({{{3.3, 0.0}, 2}});  // a person walks into the standing robot
  q.Advance(0.1);
  ASSERT_EQ(q.collision_count(), 1);
  EXPECT_EQ(q.collisions()[0].what, "person 2");
}

TEST(RobotPlantTest, SlipShortensTheTrackAndIsSeeded) {
  const World w = OpenWorld();
  PlantOptions o = Instant();
  o.slip_mean = 0.1;
  RobotPlant p(w, o, {0, 0, 0});
  p.SetWheelVelocity(Wheel::kLeft, 5.0);
  p.SetWheelVelocity(Wheel::kRight, 5.0);
  p.Advance(2.0);
  EXPECT_NEAR(p.pose().x_m, 0.9 * 0.8, 1e-6);
  EXPECT_NEAR(p.WheelPosition(Wheel::kLeft), 10.0, 1e-6);  // the encoders do not see slip

  o.slip_stddev = 0.05;
  auto run = [&](uint64_t seed) {
    PlantOptions oo = o;
    oo.seed = seed;
    RobotPlant r(w, oo, {0, 0, 0});
    r.SetWheelVelocity(Wheel::kLeft, 5.0);
    r.SetWheelVelocity(Wheel::kRight, 5.0);
    r.Advance(2.0);
    return r.pose();
  };
  const Pose2D a = run(1), b = run(1), c = run(2);
  EXPECT_EQ(a.x_m, b.x_m);
  EXPECT_EQ(a.heading_rad, b.heading_rad);
  EXPECT_NE(a.heading_rad, c.heading_rad);
  EXPECT_NE(a.heading_rad, 0.0);  // random slip differs between wheels: the robot drifts
}

}  // namespace
}  // namespace omninav::sim
