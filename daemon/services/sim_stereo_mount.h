// The simulated stereo pair (drivers/sim StereoOptions) as the obstacle mapper sees it: the
// calibration and the head mount, for every place that feeds rendered stereo into nav/obstacle
// (omninavd's simulation, the roam bench).
//
// Thread-safety: pure functions; any thread.
#pragma once

#include <opencv2/core/mat.hpp>

#include "drivers/sim/stereo_renderer.h"
#include "nav/obstacle/stereo_geometry.h"
#include "nav/obstacle/stereo_obstacles.h"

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
// That is the left band (DisparityParams::recover_left_band): with it recovered, a pixel at
// column u keeps d <= u only, so a person at 1 m is seen to +41 degrees and one at 0.5 m to +37;
// without it, the first min + num disparities columns are empty and the view ends at +31.
//
// SGBM's near limit (d > num_disparities - 1: nearer than f B / (n - 1), 0.30 m with the
// simulated 160 px x 0.12 m pair) is NOT applied, so the simulations still see what is nearer.
// With it applied the five 200-target roams of session 17 held (README), but the short roam test
// caught the robot driving off after a walker had walked through its body into the blind zone
// (small.json, seed 4), and marking an unseen floor band as an obstacle made SGBM's own
// textureless gaps into phantoms in the closed-loop tests. The robot needs a way to know its
// blind zone is free first (README, session 17).
inline void SimDisparityAsSgbm(const cv::Mat& left_depth_m, double fx_times_baseline,
                               const obstacle::DisparityParams& sgbm, cv::Mat& disparity_px) {
  disparity_px.create(left_depth_m.rows, left_depth_m.cols, CV_32F);
  const float fb = static_cast<float>(fx_times_baseline);
  const int band = sgbm.left_band_px();
  for (int y = 0; y < left_depth_m.rows; ++y) {
    const float* z = left_depth_m.ptr<float>(y);
    float* d = disparity_px.ptr<float>(y);
    for (int x = 0; x < left_depth_m.cols; ++x) {
      const float di = z[x] > 0 ? fb / z[x] : 0.f;
      const bool matched = x >= band || (sgbm.recover_left_band && di <= static_cast<float>(x));
      d[x] = matched ? di : 0.f;
    }
  }
}

}  // namespace omninav::services
