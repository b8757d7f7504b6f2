// Scene: what the cameras see at one instant — the static world plus the people's positions and
// the lighting condition — and the ray queries both renderers share.
//
// Walls, box sides and people are vertical, so a camera ray is cast in 2D along its horizontal
// direction; every object crossed is reported with its entry/exit distance and top height, and the
// renderer then decides per elevation which one the 3D ray meets (floor, surface, box top,
// ceiling).
//
// Thread-safety: SceneCaster is built once per World (immutable); SetPeople() mutates the dynamic
// part and must not race with Cast()/Shade(). One caster per rendering thread.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "drivers/sim/geometry.h"
#include "drivers/sim/world.h"

namespace omninav::sim {

struct PersonState {
  Vec2 position;
  int id = 0;  // selects the person's clothing (any non-negative number)
};

// What changes between frames besides the pose.
struct SceneState {
  std::string light = "day";        // a key of World::lights
  std::vector<PersonState> people;  // cylinders of World::people radius/height
  uint64_t noise_seed = 0;          // sensor noise of this frame
};

// A Light's scalar illumination (World Light::IlluminationAt) sampled on a 10 cm grid over the
// world's bounds and read back bilinearly: per-pixel lamp sums would cost more than the rest of
// the frame. Outside the grid the nearest edge value is used.
class LightField {
 public:
  LightField() = default;
  LightField(const World& world, const Light& light);
  float At(Vec2 p) const {
    if (flat_) return value_;
    float fx = static_cast<float>((p.x - x0_) * inv_cell_),
          fy = static_cast<float>((p.y - y0_) * inv_cell_);
    fx = fx < 0 ? 0 : (fx > max_x_ ? max_x_ : fx);
    fy = fy < 0 ? 0 : (fy > max_y_ ? max_y_ : fy);
    const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
    const float ax = fx - static_cast<float>(ix), ay = fy - static_cast<float>(iy);
    const float* r0 =
        &grid_[static_cast<size_t>(iy) * static_cast<size_t>(nx_) + static_cast<size_t>(ix)];
    const float* r1 = r0 + nx_;
    return (r0[0] * (1 - ax) + r0[1] * ax) * (1 - ay) + (r1[0] * (1 - ax) + r1[1] * ax) * ay;
  }

 private:
  bool flat_ = true;
  float value_ = 1.0f;
  double x0_ = 0, y0_ = 0, inv_cell_ = 10.0;
  int nx_ = 0;
  float max_x_ = 0, max_y_ = 0;
  std::vector<float> grid_;
};

enum class SurfaceKind : uint8_t { kWall, kBox, kPerson };

struct Hit {
  float t_in = 0, t_out = 0;  // horizontal distance of entry / exit along the unit ray (m)
  float top_m = 0;            // height of the object's top
  float u_m = 0;              // surface coordinate at the entry point
  float cos_incidence = 1;    // |cos| between the ray and the surface normal at entry
  float light = 1;            // illumination of the side at the entry point (shading included)
  uint32_t picture_mask = 0;  // walls: bit i set when picture i spans u_m (pictures 0-31)
  uint16_t object = 0;        // index into walls / boxes / people
  SurfaceKind kind = SurfaceKind::kWall;
};

constexpr int kMaxHits = 8;
struct ColumnHits {
  int n = 0;
  Hit hits[kMaxHits];
};

class SceneCaster {
 public:
  explicit SceneCaster(const World& world);

  const World& world() const { return world_; }
  void SetPeople(const std::vector<PersonState>& people);
  // The sampled field of a world light (built on first use, then cached).
  const LightField& Field(const std::string& name, const Light& light);
  const std::vector<PersonState>& people() const { return people_; }

  // All objects crossed by origin + t * dir (dir unit), nearest first, up to the first one that
  // reaches the ceiling (nothing behind it can be seen) and at most kMaxHits.
  // Each hit's `light` is taken from `field` at the entry point.
  void Cast(Vec2 origin, Vec2 dir, const LightField& field, ColumnHits& out) const;

  // Texel (BGR) of a hit's side at height z, for a pixel footprint of 2^log2_footprint_m.
  const uint8_t* ShadeSide(const Hit& h, float z_m, float log2_footprint_m) const;
  // Texel of a box or person top at world point p.
  const uint8_t* ShadeTop(const Hit& h, Vec2 p, float log2_footprint_m) const;
  const uint8_t* ShadeFloor(Vec2 p, float log2_footprint_m) const {
    return world_.floor->Sample(p.x, p.y, world_.floor->LevelFor(log2_footprint_m));
  }
  const uint8_t* ShadeCeiling(Vec2 p, float log2_footprint_m) const {
    return world_.ceiling->Sample(p.x, p.y, world_.ceiling->LevelFor(log2_footprint_m));
  }

  // What a 3D ray meets. The ray starts at `origin` at height cam_h_m, its horizontal direction is
  // `dir` (unit) and it rises tan_elevation metres per horizontal metre; `hits` is Cast() along
  // dir. `log2_angle` is log2 of the pixel's angular footprint (rad). Returns false when the ray
  // leaves the world (open worlds only); otherwise the texel, the light factor (without tint) and
  // the horizontal distance to the point seen.
  struct RaySample {
    const uint8_t* texel = nullptr;
    float light = 0;
    float t_m = 0;
  };
  inline bool Trace(const ColumnHits& hits, const Vec2& origin, const Vec2& dir, float cam_h_m,
                    float tan_elevation, float log2_angle, const LightField& light,
                    RaySample& out) const;

 private:
  const World& world_;
  std::vector<PersonState> people_;
  std::vector<std::shared_ptr<const Texture>> person_textures_;  // by id modulo size
  std::vector<double> box_cos_, box_sin_;
  std::map<std::string, LightField> fields_;
};

// Fast log2 for positive finite floats (within ~0.01), for mip selection.
inline float FastLog2(float x) {
  union {
    float f;
    uint32_t i;
  } v{x};
  const float e = static_cast<float>(static_cast<int>((v.i >> 23) & 0xff) - 128);
  v.i = (v.i & 0x007fffff) | 0x3f800000;              // mantissa in [1, 2)
  return e + v.f * (2.0f - 0.3358f * v.f) - 0.6563f;  // quadratic fit of log2 on [1, 2) + 1
}

inline bool SceneCaster::Trace(const ColumnHits& ch, const Vec2& origin, const Vec2& dir,
                               float cam_h, float te, float log2_angle, const LightField& light,
                               RaySample& out) const {
  const float ceil_h = static_cast<float>(world_.wall_height_m) - cam_h;
  const float t_floor = te < 0 ? -cam_h / te : 1e30f;
  const float t_ceil = te > 0 ? ceil_h / te : 1e30f;
  const float t_end = t_floor < t_ceil ? t_floor : t_ceil;
  auto illum = [&](Vec2 p) { return light.At(p); };
  for (int i = 0; i < ch.n; ++i) {
    const Hit& hit = ch.hits[i];
    if (hit.t_in >= t_end) break;
    const float z = cam_h + hit.t_in * te;
    if (z <= hit.top_m) {
      const float cosi = hit.cos_incidence > 0.2f ? hit.cos_incidence : 0.2f;
      out.texel = ShadeSide(hit, z, FastLog2(hit.t_in / cosi + 1e-3f) + log2_angle);
      out.light = hit.light;
      out.t_m = hit.t_in;
      return true;
    }
    if (te < 0 && hit.kind != SurfaceKind::kWall && cam_h + hit.t_out * te <= hit.top_m) {
      const float t_top = (hit.top_m - cam_h) / te;
      const Vec2 p = origin + dir * t_top;
      out.texel = ShadeTop(hit, p, FastLog2(t_top / -te + 1e-3f) + log2_angle);
      out.light = illum(p);
      out.t_m = t_top;
      return true;
    }
  }
  const bool floor = t_floor < t_ceil;
  const float t = floor ? t_floor : t_ceil;
  if (t > 1e29f) return false;
  const Vec2 p = origin + dir * t;
  // The footprint on a horizontal plane grows with the slant distance over sin(elevation).
  const float fp = FastLog2(t * (1.0f + 1.0f / (te * te)) + 1e-3f) + log2_angle;
  out.texel = floor ? ShadeFloor(p, fp) : ShadeCeiling(p, fp);
  out.light = illum(p) * (floor ? 1.0f : 0.9f);
  out.t_m = t;
  return true;
}

}  // namespace omninav::sim
