// The simulated stereo pair (drivers/sim StereoOptions) as the obstacle mapper sees it: the
// calibration and the head mount, for every place that feeds rendered stereo into nav/obstacle
// (omninavd's simulation, the roam bench).
//
// Thread-safety: pure functions; any thread.
#pragma once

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

}  // namespace omninav::services
