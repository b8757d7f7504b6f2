// Planar geometry of the simulated world: vectors, ray/segment, ray/circle and ray/rotated-box
// intersections, distances. Walls are vertical, so the 3D scene reduces to 2D ray casting plus a
// height test; everything here works in the floor plane (metres).
//
// Thread-safety: pure functions on plain values.
#pragma once

#include <cmath>
#include <optional>

namespace omninav::sim {

constexpr double kPi = 3.14159265358979323846;

struct Vec2 {
  double x = 0, y = 0;
  Vec2 operator+(Vec2 o) const { return {x + o.x, y + o.y}; }
  Vec2 operator-(Vec2 o) const { return {x - o.x, y - o.y}; }
  Vec2 operator*(double s) const { return {x * s, y * s}; }
  bool operator==(const Vec2& o) const = default;
};

inline double Dot(Vec2 a, Vec2 b) {
  return a.x * b.x + a.y * b.y;
}
inline double Cross(Vec2 a, Vec2 b) {
  return a.x * b.y - a.y * b.x;
}
inline double Norm(Vec2 a) {
  return std::hypot(a.x, a.y);
}
inline double WrapPi(double a) {
  a = std::fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  return a - kPi;
}

// Ray origin + t * dir (dir need not be unit; t is in units of |dir|) against segment a-b.
// Returns t > min_t and the fraction s in [0, 1] along a->b of the hit.
struct SegmentHit {
  double t = 0;
  double s = 0;
};
std::optional<SegmentHit> RaySegment(Vec2 origin, Vec2 dir, Vec2 a, Vec2 b, double min_t = 1e-9);

// Ray against a circle: entry and exit parameters (entry may be negative when inside).
struct Interval {
  double t_in = 0, t_out = 0;
};
std::optional<Interval> RayCircle(Vec2 origin, Vec2 dir, Vec2 center, double radius);

// A rectangle of size (sx, sy) centred at `center`, rotated by `yaw` (CCW).
struct OrientedBox {
  Vec2 center;
  double half_x = 0, half_y = 0;
  double yaw_rad = 0;
  // The 4 corners, counter-clockwise, starting at (+hx, -hy) in the box frame.
  void Corners(Vec2 out[4]) const;
  Vec2 ToLocal(Vec2 p) const;
};
// Ray against the box: entry/exit parameters (slab method in the box frame).
std::optional<Interval> RayBox(Vec2 origin, Vec2 dir, const OrientedBox& box);
// Same with cos(yaw) and sin(yaw) given (hot loops precompute them).
std::optional<Interval> RayBox(Vec2 origin, Vec2 dir, const OrientedBox& box, double cos_yaw,
                               double sin_yaw);

double PointSegmentDistance(Vec2 p, Vec2 a, Vec2 b);
// Distance from p to the box (0 inside).
double PointBoxDistance(Vec2 p, const OrientedBox& box);
// Minimum distance between segments p0-p1 and a-b (0 when they cross).
double SegmentSegmentDistance(Vec2 p0, Vec2 p1, Vec2 a, Vec2 b);

}  // namespace omninav::sim
