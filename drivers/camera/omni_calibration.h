// OmniCalibration: the geometry of an upward-looking catadioptric (mirror) camera.
//
// The raw image shows the surroundings as a ring around (center_x_px, center_y_px) between
// inner_radius_px and outer_radius_px. A pixel's angle around the centre gives the bearing of the
// ray, its radius the ray's elevation above the horizontal plane of the mirror's viewpoint. The
// same struct drives the simulator's renderer and the vision code's unwrap, so a real camera is
// supported by filling it from its own calibration (etc/omninav.toml, [camera.omni]).
//
// Mirror models (radius r as a function of elevation e, t = (e - min) / (max - min) in [0, 1]):
//   kEquiangular: r = r_in + t (r_out - r_in)            (constant angular resolution)
//   kPolynomial:  r = r_in + (r_out - r_in) (c1 t + c2 t^2 + c3 t^3), c1 + c2 + c3 = 1
// With radius_grows_with_elevation = false, the inner radius sees the highest elevation instead.
//
// Bearings are robot-frame, counter-clockwise from the nose (+x), in radians. In the image the
// nose is at image angle `nose_image_angle_rad` (atan2(v - cy, u - cx), image y down), and a
// counter-clockwise bearing moves the pixel by `image_direction` (+1: increasing image angle,
// -1: decreasing, i.e. mirrored).
//
// Thread-safety: plain value; const methods are safe from any thread.
#pragma once

#include <array>
#include <optional>
#include <string>

#include "drivers/base/status.h"

namespace omninav {

struct OmniRay {
  double bearing_rad = 0;    // robot frame, CCW from the nose, in (-pi, pi]
  double elevation_rad = 0;  // above the mirror viewpoint's horizontal plane
};

struct OmniPixel {
  double u = 0, v = 0;
};

struct OmniCalibration {
  enum class MirrorModel { kEquiangular, kPolynomial };

  int image_width_px = 640;
  int image_height_px = 480;
  double center_x_px = 320.0;
  double center_y_px = 240.0;
  double inner_radius_px = 48.0;
  double outer_radius_px = 232.0;
  double min_elevation_rad = -0.40;  // looking down toward the floor
  double max_elevation_rad = 0.55;   // looking up toward the ceiling
  double mirror_height_m = 0.60;     // viewpoint height above the floor
  MirrorModel model = MirrorModel::kEquiangular;
  std::array<double, 3> poly = {1.0, 0.0, 0.0};
  bool radius_grows_with_elevation = true;
  double nose_image_angle_rad = -1.5707963267948966;  // nose points "up" in the image
  int image_direction = -1;  // CCW bearing = counter-clockwise on screen (image y down)

  // Checks ranges (sizes positive, radii ordered and inside the image, elevations ordered,
  // polynomial monotone and summing to 1). Returns a message naming the bad field.
  Status Validate() const;

  // Pixel of a ray; nullopt when the elevation is outside [min, max].
  std::optional<OmniPixel> Project(const OmniRay& ray) const;
  // Ray through a pixel; nullopt when the pixel is outside the ring.
  std::optional<OmniRay> Unproject(const OmniPixel& px) const;

  // Radius <-> elevation along the mirror model.
  double RadiusForElevation(double elevation_rad) const;
  std::optional<double> ElevationForRadius(double radius_px) const;
};

}  // namespace omninav
