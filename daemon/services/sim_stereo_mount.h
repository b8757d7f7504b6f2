// The simulated stereo pair (drivers/sim StereoOptions) as the obstacle mapper sees it: the
// calibration and the head mount, for every place that feeds rendered stereo into nav/obstacle
// (omninavd's simulation, the roam bench).
//
// Thread-safety: pure functions; any thread.
#pragma once

#include <opencv2/core/mat.hpp>

#include "drivers/sim/stereo_renderer.h"
#include "nav/obstacle/stereo_geometry.h"

namespace omninav::services {

inline obstacle::StereoCalibration SimStereoCalibration(const sim::StereoOptions& s) {
  obstacle::StereoCalibration c;
  c.fx_px = s.intrinsics.fx_px;
  c.fy_px = s.intrinsics.fy_px;
  c.cx_px = s.intrinsics.cx_px;
  c.cy_px = s.intrinsics.cy_px;
  c.baseline_m = s.baseline_m;
  c.width_px = s.intrinsics.width_px;
  c.height_px = s.intrinsics.height_px;
  return c;
}

inline obstacle::StereoHeadMount SimStereoMount(const sim::StereoOptions& s) {
  obstacle::StereoHeadMount m;
  m.pan_axis_x_m = s.mount_forward_m;
  m.tilt_axis_height_m = s.height_m;
  m.camera_left_m = s.baseline_m / 2;  // the renderer puts the left camera half a baseline left
  return m;
}

// The renderer's true depth as the disparity SGBM would report on the rendered pair, for the
// simulations that skip SGBM for speed: d = f B / Z, but 0 (invalid) where SGBM cannot match.
// That is beyond its search range (d > num_disparities - 1: nearer than f B / (n - 1), 0.30 m
// with the simulated 160 px x 0.12 m pair) and in the left image's first num_disparities
// columns, which OpenCV's SGBM never fills (their match would lie left of the right image).
// Without this the simulations saw what the robot cannot: people right in front of the pair,
// and the left edge of the view.
inline void SimDisparityAsSgbm(const cv::Mat& left_depth_m, double fx_times_baseline,
                               int num_disparities_px, cv::Mat& disparity_px) {
  disparity_px.create(left_depth_m.rows, left_depth_m.cols, CV_32F);
  const float fb = static_cast<float>(fx_times_baseline);
  const float max_d = static_cast<float>(num_disparities_px - 1);
  for (int y = 0; y < left_depth_m.rows; ++y) {
    const float* z = left_depth_m.ptr<float>(y);
    float* d = disparity_px.ptr<float>(y);
    for (int x = 0; x < left_depth_m.cols; ++x) {
      const float v = z[x] > 0 ? fb / z[x] : 0.f;
      d[x] = (x < num_disparities_px || v > max_d) ? 0.f : v;
    }
  }
}

}  // namespace omninav::services
