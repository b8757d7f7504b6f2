// People: deterministic random walkers of a world. Each person walks straight, collision-free legs
// (a disc of the world's person radius never touches a wall or box) between random reachable floor
// points at the world's speed, pausing 0.5-3 s at each. Positions are a pure function of the seed
// and the simulated time, so any run and any renderer see the same people.
//
// Reachable floor: cells of a 0.1 m grid with enough clearance, flood-filled from the world's start
// pose. People start at least 1.5 m from the start pose. They do not avoid each other or the robot
// (the robot plant counts a person walking into it as a collision).
//
// Thread-safety: At() extends an internal cache; one PeopleSim per thread, or guard it.
#pragma once

#include <cstdint>
#include <vector>

#include "drivers/sim/rng.h"
#include "drivers/sim/scene.h"
#include "drivers/sim/world.h"

namespace omninav::sim {

// What the robot's cameras see of `people` around a robot standing at `robot`: nobody inside the
// robot's body. The walkers' schedules ignore the robot (so that they stay a pure function of
// time, shared by every renderer), and one walking through the robot's place would put a camera
// inside a person: a panorama of nothing but clothing that matches no stored view, which no real
// robot sees (people step around a robot). Each person whose disc overlaps the robot's is moved
// radially out until the discs touch. The plant's contact count still uses the unmoved positions.
std::vector<PersonState> SteppedAsideFrom(std::vector<PersonState> people, Vec2 robot,
                                          double robot_radius_m, double person_radius_m);

class PeopleSim {
 public:
  // count < 0 means world.people.count; seed defaults to world.people.seed.
  explicit PeopleSim(const World& world, int count = -1);
  PeopleSim(const World& world, int count, uint64_t seed);

  int count() const { return static_cast<int>(walkers_.size()); }
  // Positions at simulated time t_s >= 0 (ids 0..count-1).
  std::vector<PersonState> At(double t_s);
  // The reachable free cells' centres (used for sampling; exposed for tests and drawings).
  const std::vector<Vec2>& free_points() const { return free_; }

 private:
  struct Leg {
    double t0, t1;  // moving from a at t0 to b at t1, then standing at b until the next leg
    Vec2 a, b;
  };
  struct Walker {
    Rng rng;
    std::vector<Leg> legs;
  };
  void Init(int count, uint64_t seed);
  void Extend(Walker& w);

  const World& world_;
  std::vector<Vec2> free_;
  std::vector<Walker> walkers_;
};

}  // namespace omninav::sim
