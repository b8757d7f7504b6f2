// World: a simulated indoor environment loaded from the JSON format of
// /work/shared/spec/world-format.md (walls, furniture boxes, textures, lights, people, start pose,
// teaching route).
//
// LoadWorld() is strict: unknown keys, wrong types, impossible geometry (zero-length walls,
// non-positive sizes, pictures that do not fit on their wall), unknown procedural names and missing
// image files are errors naming the file and the JSON path, e.g.
//   "office.json: walls[12].to: expected [x, y]".
// Keys named "x-..." are ignored anywhere. Loading runs at start-up and may allocate freely.
//
// Thread-safety: a loaded World is immutable; share it by const reference / shared_ptr.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "drivers/base/status.h"
#include "drivers/sim/geometry.h"
#include "drivers/sim/pose2d.h"
#include "drivers/sim/texture.h"

namespace omninav::sim {

// A picture hung on a wall: lower-left corner at (u0_m along the wall from `from`, z0_m above the
// floor).
struct Picture {
  double u0_m = 0, z0_m = 0, width_m = 0, height_m = 0;
  std::shared_ptr<const Texture> texture;
  std::string source;  // image file (resolved path) or "procedural:<kind>"
};

struct Wall {
  Vec2 from, to;
  double height_m = 2.5;
  std::shared_ptr<const Texture> base;
  std::vector<Picture> pictures;
  double length_m() const { return Norm(to - from); }
};

struct Box {
  OrientedBox shape;
  double height_m = 0;
  std::shared_ptr<const Texture> texture;  // sides (u along the perimeter) and top (u, v = x, y)
};

struct Lamp {
  Vec2 at;
  double radius_m = 0;
  double gain = 0;
};

// Illumination at floor point p: gain * tint * (1 + sum_lamps lamp.gain * f(|p - at| / radius)),
// f(s) = (1 - s^2)^2 for s < 1, else 0. Lamps therefore brighten a dim ambient locally.
struct Light {
  double gain = 1.0;
  std::array<double, 3> tint_rgb = {1.0, 1.0, 1.0};
  std::vector<Lamp> lamps;
  double IlluminationAt(Vec2 p) const;  // the scalar factor without tint
};

struct PeopleSpec {
  int count = 0;
  double radius_m = 0.22;
  double height_m = 1.75;
  double speed_mps = 0.7;
  uint64_t seed = 0;
};

struct World {
  std::string name;
  std::string path;  // the file it was loaded from
  double wall_height_m = 2.5;
  std::shared_ptr<const Texture> floor, ceiling;
  std::vector<Wall> walls;
  std::vector<Box> boxes;
  std::map<std::string, Light> lights;  // always holds "day"
  PeopleSpec people;
  Pose2D start;
  std::vector<Vec2> route;

  // Axis-aligned bounds of all walls and boxes.
  Vec2 min_corner() const;
  Vec2 max_corner() const;
  // Distance from p to the nearest wall or box (0 inside a box). Ignores people.
  double Clearance(Vec2 p) const;
  // True when a disc of `radius` swept from a to b touches no wall or box.
  bool SegmentClear(Vec2 a, Vec2 b, double radius) const;
  // First wall/box hit along the ray (any height), distance in metres; nullopt when none.
  std::optional<double> CastRay2D(Vec2 origin, double angle_rad) const;
};

// Loads and validates a world file. Exceptions never escape.
Result<World> LoadWorld(const std::string& path);
// Same from a JSON text; `path` is used for messages and to resolve relative texture_paths.
Result<World> ParseWorld(const std::string& json_text, const std::string& path);

}  // namespace omninav::sim
