// StereoRenderer: a rectified stereo pair of pinhole cameras on a pan head, looking forward and
// tilted down, rendering walls, boxes (sides and tops), people and floor, plus the true depth of
// every left pixel for tests of the obstacle detector.
//
// Geometry: the pan axis stands `mount_forward_m` ahead of the robot centre; the pair's midpoint is
// on that axis at `height_m`. With pan = 0 the optical axes point along the robot's nose, pitched
// down by `tilt_rad`; the right camera sits baseline_m / 2 to the right of the midpoint, the left
// one to the left. Both share the intrinsics and are rectified (parallel axes), so a point at depth
// Z has disparity fx * baseline / Z. Depth is the Z of the left camera's frame (x right, y down,
// z forward), metres, 0 where nothing is seen.
//
// Thread-safety: Render() mutates per-frame state; one renderer per thread; the World must outlive
// it.
#pragma once

#include <opencv2/core/mat.hpp>

#include <string>
#include <vector>

#include "drivers/base/status.h"
#include "drivers/sim/pose2d.h"
#include "drivers/sim/scene.h"
#include "drivers/sim/world.h"

namespace omninav::sim {

// The simulated robot's stereo lens: 160 px at 320 px width is a +-45 degree view (a common
// wide stereo module), so people beside the path are seen, and at 64 disparities SGBM reaches
// 0.30 m. The earlier 250 px (+-33 degrees, 0.48 m) missed people at the side and right in front.
struct PinholeIntrinsics {
  int width_px = 320;
  int height_px = 240;
  double fx_px = 160.0;
  double fy_px = 160.0;
  double cx_px = 159.5;
  double cy_px = 119.5;
};

struct StereoOptions {
  PinholeIntrinsics intrinsics;
  double baseline_m = 0.12;
  double height_m = 0.45;         // optical centres above the floor
  double tilt_rad = 0.30;         // pitched down
  double mount_forward_m = 0.15;  // pan axis ahead of the robot centre
  double noise_stddev_dn = 2.0;
  double exposure = 1.0;
};

struct StereoFrame {
  cv::Mat left, right;   // CV_8UC3 BGR
  cv::Mat left_depth_m;  // CV_32F, Z in the left camera frame, 0 = nothing seen
};

class StereoRenderer {
 public:
  StereoRenderer(const World& world, StereoOptions options = {});

  // pan_rad: the head's angle relative to the robot's nose (CCW positive).
  Status Render(const Pose2D& pose, double pan_rad, const SceneState& scene, StereoFrame& out);

  const StereoOptions& options() const { return opt_; }

 private:
  Status RenderOne(Vec2 centre, double yaw, const std::string& light_name, const Light& light,
                   uint64_t noise_seed, cv::Mat& image, cv::Mat* depth);

  // Per pixel, fixed by intrinsics and tilt: its bearing bin, elevation slope and 1 / |horizontal
  // part of the ray|. Per frame, one horizontal ray is cast per bin (bins are 4x finer than the
  // pixels), as in the omni renderer.
  struct PixelRay {
    uint16_t bin;
    float tan_elevation;
    float inv_horizontal;  // Z depth = horizontal distance * inv_horizontal
    bool valid;
  };
  void Precompute();

  const World& world_;
  StereoOptions opt_;
  Status status_;
  std::vector<PixelRay> rays_;
  std::vector<double> bin_bearing_;  // relative to the head's yaw, CCW
  std::vector<ColumnHits> bins_;
  std::vector<Vec2> bin_dir_;
  SceneCaster caster_;
  std::vector<int8_t> noise_;
};

}  // namespace omninav::sim
