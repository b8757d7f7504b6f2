// A tiny ray caster for stereo tests: axis-aligned textured rectangles (floor, walls, boxes) in
// the robot frame, seen by the rectified pair on the pan-tilt head. Gives the left image, the
// right image and the left camera's ground-truth disparity.
#pragma once

#include <opencv2/core.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "nav/obstacle/stereo_geometry.h"

namespace omninav::obstacle::testing {

// A rectangle on the plane coordinate[axis] == value, bounded on the two other axes.
struct Rect {
  int axis;
  double value;
  double lo[3], hi[3];  // bounds per axis (the `axis` entry is ignored)
};

inline Rect Floor(double half = 20) {
  return {2, 0.0, {-half, -half, 0}, {half, half, 0}};
}
// A wall facing the robot at x = d, |y| <= half_width, 0 <= z <= height.
inline Rect WallX(double d, double half_width, double height) {
  return {0, d, {0, -half_width, 0}, {0, half_width, height}};
}
inline Rect WallY(double y, double x0, double x1, double height) {
  return {1, y, {x0, 0, 0}, {x1, 0, height}};
}
inline Rect Shelf(double z, double x0, double x1, double half_width) {
  return {2, z, {x0, -half_width, 0}, {x1, half_width, 0}};
}

// Value noise texture in [0, 255] on plane coordinates (a, b), metres.
inline double Hash(int64_t i, int64_t j, int64_t k) {
  uint64_t h = static_cast<uint64_t>(i) * 0x9E3779B97F4A7C15ull ^
               static_cast<uint64_t>(j) * 0xC2B2AE3D27D4EB4Full ^
               static_cast<uint64_t>(k) * 0x165667B19E3779F9ull;
  h ^= h >> 29;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 32;
  return static_cast<double>(h & 0xFFFF) / 65535.0;
}
inline double Noise(double a, double b, double cell, int64_t seed) {
  const double fa = a / cell, fb = b / cell;
  const int64_t ia = static_cast<int64_t>(std::floor(fa)),
                ib = static_cast<int64_t>(std::floor(fb));
  const double ta = fa - static_cast<double>(ia), tb = fb - static_cast<double>(ib);
  const double v00 = Hash(ia, ib, seed), v10 = Hash(ia + 1, ib, seed);
  const double v01 = Hash(ia, ib + 1, seed), v11 = Hash(ia + 1, ib + 1, seed);
  return (v00 * (1 - ta) + v10 * ta) * (1 - tb) + (v01 * (1 - ta) + v11 * ta) * tb;
}
inline double Texture(double a, double b, int plane) {
  return 255.0 * (0.5 * Noise(a, b, 0.012, plane) + 0.3 * Noise(a, b, 0.04, plane + 7) +
                  0.2 * Noise(a, b, 0.15, plane + 13));
}

struct Rendered {
  cv::Mat left, right;   // GRAY8
  cv::Mat disparity_px;  // CV_32F, left camera, 0 where nothing was hit
};

// Casts the ray of pixel (u, v) of a camera mounted as `mount`; returns the camera-frame depth
// and the texture value, or depth inf.
inline double Cast(const std::vector<Rect>& scene, const StereoCalibration& c,
                   const StereoHeadMount& mount, const HeadAngles& head, double u, double v,
                   double& value) {
  const Point3 o = CameraOrigin(mount, head);
  const Point3 p =
      CameraToRobot((u - c.cx_px) / c.fx_px, (v - c.cy_px) / c.fy_px, 1.0, mount, head);
  const double O[3] = {o.x, o.y, o.z};
  const double D[3] = {double{p.x} - double{o.x}, double{p.y} - double{o.y},
                       double{p.z} - double{o.z}};
  double best = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < scene.size(); ++k) {
    const Rect& r = scene[k];
    if (std::fabs(D[r.axis]) < 1e-12) continue;
    const double t = (r.value - O[r.axis]) / D[r.axis];
    if (!(t > 1e-6) || t >= best) continue;
    double hit[3];
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      hit[a] = O[a] + t * D[a];
      if (a != r.axis && (hit[a] < r.lo[a] || hit[a] > r.hi[a])) inside = false;
    }
    if (!inside) continue;
    best = t;
    const int a0 = r.axis == 0 ? 1 : 0, a1 = r.axis == 2 ? 1 : 2;
    value = Texture(hit[a0], hit[a1], static_cast<int>(k));
  }
  return best;  // the ray's camera z component is 1, so t is the depth
}

inline Rendered Render(const std::vector<Rect>& scene, const StereoCalibration& c,
                       StereoHeadMount mount, const HeadAngles& head) {
  Rendered out;
  out.left.create(c.height_px, c.width_px, CV_8UC1);
  out.right.create(c.height_px, c.width_px, CV_8UC1);
  out.disparity_px.create(c.height_px, c.width_px, CV_32F);
  StereoHeadMount right = mount;
  right.camera_left_m -= c.baseline_m;
  for (int v = 0; v < c.height_px; ++v) {
    for (int u = 0; u < c.width_px; ++u) {
      double val = 0;
      const double z = Cast(scene, c, mount, head, u, v, val);
      out.left.at<uint8_t>(v, u) = static_cast<uint8_t>(std::isfinite(z) ? val : 0);
      out.disparity_px.at<float>(v, u) =
          std::isfinite(z) ? static_cast<float>(c.fx_px * c.baseline_m / z) : 0.0f;
      double val_r = 0;
      const double zr = Cast(scene, c, right, head, u, v, val_r);
      out.right.at<uint8_t>(v, u) = static_cast<uint8_t>(std::isfinite(zr) ? val_r : 0);
    }
  }
  return out;
}

inline StereoCalibration TestCalibration() {
  StereoCalibration c;
  c.fx_px = c.fy_px = 400;
  c.width_px = 640;
  c.height_px = 480;
  c.cx_px = 319.5;
  c.cy_px = 239.5;
  c.baseline_m = 0.12;
  return c;
}
inline StereoHeadMount TestMount() {
  StereoHeadMount m;
  m.pan_axis_x_m = 0.10;
  m.tilt_axis_height_m = 0.80;
  m.camera_forward_m = 0.05;
  m.camera_left_m = 0.06;  // half the baseline: the pair is centred on the head
  return m;
}

}  // namespace omninav::obstacle::testing
