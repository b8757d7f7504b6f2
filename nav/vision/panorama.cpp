#include "nav/vision/panorama.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "nav/vision/angles.h"

namespace omninav {

PanoramaGeometry PanoramaGeometry::Vardy(int width, int height, double min_elev, double max_elev) {
  PanoramaGeometry g;
  g.width_px = width;
  g.height_px = height;
  g.bearing_offset_rad = 0.0;
  g.bearing_direction = -1;
  g.min_elevation_rad = min_elev;
  g.max_elevation_rad = max_elev;
  return g;
}

Status PanoramaGeometry::Validate() const {
  if (width_px < 8 || height_px < 8) return Status::Invalid("panorama: size must be >= 8 x 8 px");
  if (bearing_direction != 1 && bearing_direction != -1)
    return Status::Invalid("panorama: bearing_direction must be +1 or -1");
  if (!std::isfinite(bearing_offset_rad))
    return Status::Invalid("panorama: bearing_offset_rad must be finite");
  if (!(std::isfinite(min_elevation_rad) && std::isfinite(max_elevation_rad) &&
        max_elevation_rad > min_elevation_rad))
    return Status::Invalid("panorama: need min_elevation_rad < max_elevation_rad");
  return Status::Ok();
}

double PanoramaGeometry::BearingForColumn(double x) const {
  return WrapPi(bearing_offset_rad + bearing_direction * kTwoPi * x / width_px);
}

double PanoramaGeometry::ColumnForBearing(double bearing_rad) const {
  double x = bearing_direction * WrapPi(bearing_rad - bearing_offset_rad) * width_px / kTwoPi;
  x = std::fmod(x, static_cast<double>(width_px));
  if (x < 0) x += width_px;
  return x;
}

double PanoramaGeometry::ElevationForRow(double y) const {
  const double step = (max_elevation_rad - min_elevation_rad) / height_px;
  return max_elevation_rad - (y + 0.5) * step;
}

double PanoramaGeometry::RowForElevation(double elevation_rad) const {
  const double step = (max_elevation_rad - min_elevation_rad) / height_px;
  return (max_elevation_rad - elevation_rad) / step - 0.5;
}

double PanoramaGeometry::PixelsPerRadian() const {
  return width_px / kTwoPi;
}

Result<Unwrapper> Unwrapper::Create(const OmniCalibration& calibration,
                                    const PanoramaOptions& options) {
  if (Status s = calibration.Validate(); !s.ok()) return s;
  Unwrapper u;
  u.calibration_ = calibration;
  PanoramaGeometry& g = u.geometry_;
  g.width_px = options.width_px;
  g.height_px = options.height_px;
  g.bearing_offset_rad = options.bearing_offset_rad;
  g.bearing_direction = options.bearing_direction;
  g.min_elevation_rad = std::isnan(options.min_elevation_rad) ? calibration.min_elevation_rad
                                                              : options.min_elevation_rad;
  g.max_elevation_rad = std::isnan(options.max_elevation_rad) ? calibration.max_elevation_rad
                                                              : options.max_elevation_rad;
  if (Status s = g.Validate(); !s.ok()) return s;

  cv::Mat map_x(g.height_px, g.width_px, CV_32FC1), map_y(g.height_px, g.width_px, CV_32FC1);
  for (int y = 0; y < g.height_px; ++y) {
    const double elevation = g.ElevationForRow(y);
    for (int x = 0; x < g.width_px; ++x) {
      const auto px = calibration.Project({g.BearingForColumn(x), elevation});
      // Rays outside the mirror's elevation range map outside the image: remap's constant border
      // makes them black instead of repeating the ring edge.
      map_x.at<float>(y, x) = px ? static_cast<float>(px->u) : -10.0f;
      map_y.at<float>(y, x) = px ? static_cast<float>(px->v) : -10.0f;
    }
  }
  // Fixed-point maps make remap about twice as fast as float maps for the same result.
  cv::convertMaps(map_x, map_y, u.map1_, u.map2_, CV_16SC2);
  return u;
}

Status Unwrapper::Unwrap(const cv::Mat& raw, cv::Mat& out) const {
  if (raw.empty()) return Status::Invalid("unwrap: empty image");
  if (raw.cols != calibration_.image_width_px || raw.rows != calibration_.image_height_px)
    return Status::Invalid("unwrap: image is " + std::to_string(raw.cols) + "x" +
                           std::to_string(raw.rows) + ", calibration expects " +
                           std::to_string(calibration_.image_width_px) + "x" +
                           std::to_string(calibration_.image_height_px));
  if (raw.type() == CV_8UC1) {
    cv::remap(raw, out, map1_, map2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    return Status::Ok();
  }
  if (raw.type() == CV_8UC3) {
    // Remap the colour image first (the panorama is smaller than the raw image), then grey it.
    cv::Mat colour;
    cv::remap(raw, colour, map1_, map2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
    cv::cvtColor(colour, out, cv::COLOR_BGR2GRAY);
    return Status::Ok();
  }
  return Status::Invalid("unwrap: image must be CV_8UC1 or CV_8UC3");
}

}  // namespace omninav
