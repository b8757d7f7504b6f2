// Panorama geometry and the unwrap of a raw catadioptric image into a panorama.
//
// Bearing convention (homing.md, "Conventions"): column x (pixel centres at integer x) has bearing
//   beta(x) = wrap(bearing_offset_rad + bearing_direction * 2 pi x / width_px)
// Vardy's database is offset 0, direction -1 (column 0 = nose, columns increase clockwise); that
// is also our default, so our panoramas read left to right like a person turning right. Rows:
// row 0 (top) is max_elevation_rad, the last row min_elevation_rad, linear in elevation.
//
// Default panorama: 720 x 180 px over the calibration's full elevation range (for the default
// calibration -0.40 .. 0.55 rad: 0.5 deg per column, about 0.3 deg per row, close to the raw ring's
// own radial sampling).
//
// Thread-safety: PanoramaGeometry is a plain value. An Unwrapper is immutable after Create();
// Unwrap() is const and may be called from any thread (each call writes only its `out`).
#pragma once

#include <opencv2/core/mat.hpp>

#include <limits>

#include "drivers/base/status.h"
#include "drivers/camera/omni_calibration.h"

namespace omninav {

struct PanoramaOptions {
  int width_px = 720;
  int height_px = 180;
  double bearing_offset_rad = 0.0;  // bearing of column 0
  int bearing_direction = -1;       // +1: columns increase counter-clockwise; -1: clockwise
  // Elevation range of the panorama; NaN means "the calibration's range".
  double min_elevation_rad = std::numeric_limits<double>::quiet_NaN();
  double max_elevation_rad = std::numeric_limits<double>::quiet_NaN();
};

struct PanoramaGeometry {
  int width_px = 720;
  int height_px = 180;
  double bearing_offset_rad = 0.0;
  int bearing_direction = -1;
  double min_elevation_rad = -0.40;
  double max_elevation_rad = 0.55;

  // Vardy's convention for a panorama `width` wide and elevations [min, max].
  static PanoramaGeometry Vardy(int width, int height, double min_elev, double max_elev);

  Status Validate() const;
  double BearingForColumn(double x) const;            // in (-pi, pi]
  double ColumnForBearing(double bearing_rad) const;  // in [0, width)
  double ElevationForRow(double y) const;
  double RowForElevation(double elevation_rad) const;
  double PixelsPerRadian() const;
};

class Unwrapper {
 public:
  // Fails (EINVAL with the reason) on an invalid calibration or options.
  static Result<Unwrapper> Create(const OmniCalibration& calibration,
                                  const PanoramaOptions& options = {});

  // raw: the calibration's size, CV_8UC1 or CV_8UC3 (BGR). out: CV_8UC1 panorama (pixels whose
  // ray the mirror does not see are 0). Empty or wrong-size/type input -> EINVAL, `out` untouched.
  Status Unwrap(const cv::Mat& raw, cv::Mat& out) const;

  const PanoramaGeometry& geometry() const { return geometry_; }
  const OmniCalibration& calibration() const { return calibration_; }

 private:
  Unwrapper() = default;
  OmniCalibration calibration_;
  PanoramaGeometry geometry_;
  cv::Mat map1_, map2_;  // fixed-point maps for cv::remap (convertMaps), built once
};

}  // namespace omninav
