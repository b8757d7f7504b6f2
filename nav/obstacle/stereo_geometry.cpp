#include "nav/obstacle/stereo_geometry.h"

#include <cmath>

namespace omninav::obstacle {

Status StereoCalibration::Validate() const {
  if (!(fx_px > 0 && fy_px > 0)) return Status::Invalid("stereo: focal lengths must be > 0");
  if (!(baseline_m > 0)) return Status::Invalid("stereo: baseline_m must be > 0");
  if (width_px <= 0 || height_px <= 0) return Status::Invalid("stereo: image size must be > 0");
  if (!(cx_px >= 0 && cx_px < width_px && cy_px >= 0 && cy_px < height_px)) {
    return Status::Invalid("stereo: principal point outside the image");
  }
  return Status::Ok();
}

Point3 CameraToRobot(double xc, double yc, double zc, const StereoHeadMount& m,
                     const HeadAngles& h) {
  // Camera -> head axes, plus the camera's offset from the tilt axis.
  const double hx = zc + m.camera_forward_m;
  const double hy = -xc + m.camera_left_m;
  const double hz = -yc + m.camera_up_m;
  // Tilt (positive down) about the head's y axis.
  const double ct = std::cos(h.tilt_rad), st = std::sin(h.tilt_rad);
  const double tx = ct * hx + st * hz;
  const double tz = -st * hx + ct * hz;
  // Pan about z, then the head's position on the robot.
  const double cp = std::cos(h.pan_rad), sp = std::sin(h.pan_rad);
  return {static_cast<float>(m.pan_axis_x_m + cp * tx - sp * hy),
          static_cast<float>(m.pan_axis_y_m + sp * tx + cp * hy),
          static_cast<float>(m.tilt_axis_height_m + tz)};
}

Point3 CameraOrigin(const StereoHeadMount& mount, const HeadAngles& head) {
  return CameraToRobot(0, 0, 0, mount, head);
}

void DisparityToPoints(const cv::Mat& disparity_px, const StereoCalibration& c,
                       const StereoHeadMount& mount, const HeadAngles& head, int stride_px,
                       double min_disparity_px, double max_range_m, std::vector<Point3>& out) {
  out.clear();
  if (disparity_px.empty() || disparity_px.type() != CV_32F) return;
  const int stride = std::max(1, stride_px);
  const double fb = c.fx_px * c.baseline_m;
  for (int v = 0; v < disparity_px.rows; v += stride) {
    const float* row = disparity_px.ptr<float>(v);
    for (int u = 0; u < disparity_px.cols; u += stride) {
      const double d = row[u];
      if (!(d > min_disparity_px)) continue;
      const double z = fb / d;
      const double x = (u - c.cx_px) * z / c.fx_px;
      const double y = (v - c.cy_px) * z / c.fy_px;
      if (x * x + y * y + z * z > max_range_m * max_range_m) continue;
      out.push_back(CameraToRobot(x, y, z, mount, head));
    }
  }
}

}  // namespace omninav::obstacle
