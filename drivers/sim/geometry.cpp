#include "drivers/sim/geometry.h"

#include <algorithm>
#include <utility>

namespace omninav::sim {

std::optional<SegmentHit> RaySegment(Vec2 origin, Vec2 dir, Vec2 a, Vec2 b, double min_t) {
  const Vec2 e = b - a;
  const double den = Cross(dir, e);
  if (std::abs(den) < 1e-15) return std::nullopt;  // parallel: a grazing ray sees nothing
  const Vec2 w = a - origin;
  const double t = Cross(w, e) / den;
  const double s = Cross(w, dir) / den;
  if (t <= min_t || s < 0 || s > 1) return std::nullopt;
  return SegmentHit{t, s};
}

std::optional<Interval> RayCircle(Vec2 origin, Vec2 dir, Vec2 center, double radius) {
  const Vec2 w = origin - center;
  const double a = Dot(dir, dir);
  const double b = Dot(w, dir);
  const double c = Dot(w, w) - radius * radius;
  const double disc = b * b - a * c;
  if (disc < 0 || a == 0) return std::nullopt;
  const double sq = std::sqrt(disc);
  const double t_out = (-b + sq) / a;
  if (t_out <= 0) return std::nullopt;
  return Interval{(-b - sq) / a, t_out};
}

Vec2 OrientedBox::ToLocal(Vec2 p) const {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const Vec2 d = p - center;
  return {c * d.x + s * d.y, -s * d.x + c * d.y};
}

void OrientedBox::Corners(Vec2 out[4]) const {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const double lx[4] = {half_x, half_x, -half_x, -half_x};
  const double ly[4] = {-half_y, half_y, half_y, -half_y};
  for (int i = 0; i < 4; ++i)
    out[i] = {center.x + c * lx[i] - s * ly[i], center.y + s * lx[i] + c * ly[i]};
}

std::optional<Interval> RayBox(Vec2 origin, Vec2 dir, const OrientedBox& box) {
  return RayBox(origin, dir, box, std::cos(box.yaw_rad), std::sin(box.yaw_rad));
}

std::optional<Interval> RayBox(Vec2 origin, Vec2 dir, const OrientedBox& box, double c, double s) {
  const Vec2 w = origin - box.center;
  const Vec2 o{c * w.x + s * w.y, -s * w.x + c * w.y};
  const Vec2 d{c * dir.x + s * dir.y, -s * dir.x + c * dir.y};
  double t0 = -1e300, t1 = 1e300;
  const double oc[2] = {o.x, o.y}, dc[2] = {d.x, d.y}, h[2] = {box.half_x, box.half_y};
  for (int i = 0; i < 2; ++i) {
    if (std::abs(dc[i]) < 1e-15) {
      if (oc[i] < -h[i] || oc[i] > h[i]) return std::nullopt;
      continue;
    }
    double ta = (-h[i] - oc[i]) / dc[i], tb = (h[i] - oc[i]) / dc[i];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 > t1 || t1 <= 0) return std::nullopt;
  return Interval{t0, t1};
}

double PointSegmentDistance(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 e = b - a;
  const double len2 = Dot(e, e);
  double s = len2 > 0 ? Dot(p - a, e) / len2 : 0.0;
  s = std::clamp(s, 0.0, 1.0);
  return Norm(p - (a + e * s));
}

double PointBoxDistance(Vec2 p, const OrientedBox& box) {
  const Vec2 l = box.ToLocal(p);
  const double dx = std::max(std::abs(l.x) - box.half_x, 0.0);
  const double dy = std::max(std::abs(l.y) - box.half_y, 0.0);
  return std::hypot(dx, dy);
}

double SegmentSegmentDistance(Vec2 p0, Vec2 p1, Vec2 a, Vec2 b) {
  const Vec2 d = p1 - p0;
  if (Norm(d) > 0 && RaySegment(p0, d, a, b, -1e-12)) {
    const auto h = RaySegment(p0, d, a, b, -1e-12);
    if (h->t <= 1.0) return 0.0;
  }
  return std::min({PointSegmentDistance(p0, a, b), PointSegmentDistance(p1, a, b),
                   PointSegmentDistance(a, p0, p1), PointSegmentDistance(b, p0, p1)});
}

}  // namespace omninav::sim
