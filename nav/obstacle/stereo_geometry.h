// Stereo geometry: the calibration of the rectified stereo pair, how it is mounted on the
// pan-tilt head, and the conversion of a disparity image into 3-D points in the robot frame.
//
// Frames. Camera (OpenCV): x right, y down, z along the optical axis, origin at the rectified
// left camera. Head: x forward (the optical axis at zero tilt), y left, z up, origin on the tilt
// axis. Robot: x nose, y left, z up, origin on the floor under the middle of the wheel axle.
// Tilt is positive looking down; pan is counter-clockwise seen from above (positive = left).
//
// Thread-safety: plain values and pure functions; the obstacle thread calls DisparityToPoints.
#pragma once

#include <opencv2/core/mat.hpp>

#include <vector>

#include "drivers/base/status.h"
#include "drivers/base/time.h"
#include "nav/obstacle/point3.h"

namespace omninav::obstacle {

struct StereoCalibration {
  double fx_px = 0, fy_px = 0;  // rectified focal lengths
  double cx_px = 0, cy_px = 0;  // rectified principal point (left camera)
  double baseline_m = 0;        // left-to-right optical centre distance
  int width_px = 0, height_px = 0;
  Status Validate() const;
};

struct StereoHeadMount {
  double pan_axis_x_m = 0;  // pan axis position in the robot frame
  double pan_axis_y_m = 0;
  double tilt_axis_height_m = 0;  // above the floor
  // Left camera optical centre relative to the tilt axis, in the head frame.
  double camera_forward_m = 0;
  double camera_left_m = 0;  // + half the baseline for a pair centred on the head
  double camera_up_m = 0;
};

// The head's measured angles at the stereo frame's exposure (from the head drive's encoder).
struct HeadAngles {
  double pan_rad = 0;
  double tilt_rad = 0;  // positive: looking down
};

// Robot-frame position of a camera-frame point.
Point3 CameraToRobot(double xc, double yc, double zc, const StereoHeadMount& mount,
                     const HeadAngles& head);
// Robot-frame position of the left camera's optical centre.
Point3 CameraOrigin(const StereoHeadMount& mount, const HeadAngles& head);

// Every `stride_px`-th pixel with disparity > min_disparity_px (CV_32F, pixels) becomes a
// robot-frame point; points farther than max_range_m from the camera are dropped. `out` is
// cleared and refilled; once its capacity covers a frame it does not allocate again.
void DisparityToPoints(const cv::Mat& disparity_px, const StereoCalibration& calib,
                       const StereoHeadMount& mount, const HeadAngles& head, int stride_px,
                       double min_disparity_px, double max_range_m, std::vector<Point3>& out);

}  // namespace omninav::obstacle
