#include "drivers/camera/omni_calibration.h"

#include <algorithm>
#include <cmath>

namespace omninav {
namespace {

constexpr double kPi = 3.14159265358979323846;

double WrapPi(double a) {
  a = std::fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  return a - kPi;
}

}  // namespace

Status OmniCalibration::Validate() const {
  if (image_width_px <= 0 || image_height_px <= 0)
    return Status::Invalid("omni: image size must be positive");
  if (!(inner_radius_px >= 0 && outer_radius_px > inner_radius_px))
    return Status::Invalid("omni: need 0 <= inner_radius_px < outer_radius_px");
  if (center_x_px - outer_radius_px < -0.5 ||
      center_x_px + outer_radius_px > image_width_px + 0.5 ||
      center_y_px - outer_radius_px < -0.5 || center_y_px + outer_radius_px > image_height_px + 0.5)
    return Status::Invalid("omni: the outer ring does not fit in the image");
  if (!(max_elevation_rad > min_elevation_rad) || min_elevation_rad <= -kPi / 2 ||
      max_elevation_rad >= kPi / 2)
    return Status::Invalid("omni: need -pi/2 < min_elevation_rad < max_elevation_rad < pi/2");
  if (mirror_height_m <= 0) return Status::Invalid("omni: mirror_height_m must be positive");
  if (image_direction != 1 && image_direction != -1)
    return Status::Invalid("omni: image_direction must be +1 or -1");
  if (model == MirrorModel::kPolynomial) {
    if (std::abs(poly[0] + poly[1] + poly[2] - 1.0) > 1e-6)
      return Status::Invalid("omni: polynomial coefficients must sum to 1");
    // Monotone on [0, 1]: derivative c1 + 2 c2 t + 3 c3 t^2 > 0 at a fine sampling.
    for (int i = 0; i <= 100; ++i) {
      const double t = i / 100.0;
      if (poly[0] + 2 * poly[1] * t + 3 * poly[2] * t * t <= 0)
        return Status::Invalid("omni: polynomial mirror model must be increasing on [0, 1]");
    }
  }
  return Status::Ok();
}

double OmniCalibration::RadiusForElevation(double elevation_rad) const {
  double t = (elevation_rad - min_elevation_rad) / (max_elevation_rad - min_elevation_rad);
  if (!radius_grows_with_elevation) t = 1.0 - t;
  double f = t;
  if (model == MirrorModel::kPolynomial) f = poly[0] * t + poly[1] * t * t + poly[2] * t * t * t;
  return inner_radius_px + (outer_radius_px - inner_radius_px) * f;
}

std::optional<double> OmniCalibration::ElevationForRadius(double radius_px) const {
  // A micro-pixel of slack so that Project() at the exact ring edges round-trips.
  constexpr double kEdgeSlackPx = 1e-6;
  if (radius_px < inner_radius_px - kEdgeSlackPx || radius_px > outer_radius_px + kEdgeSlackPx)
    return std::nullopt;
  const double f =
      std::clamp((radius_px - inner_radius_px) / (outer_radius_px - inner_radius_px), 0.0, 1.0);
  double t = f;
  if (model == MirrorModel::kPolynomial) {
    // The model is monotone (Validate), so bisection finds the unique t with p(t) = f.
    double lo = 0, hi = 1;
    for (int i = 0; i < 50; ++i) {
      const double mid = 0.5 * (lo + hi);
      const double p = poly[0] * mid + poly[1] * mid * mid + poly[2] * mid * mid * mid;
      (p < f ? lo : hi) = mid;
    }
    t = 0.5 * (lo + hi);
  }
  if (!radius_grows_with_elevation) t = 1.0 - t;
  return min_elevation_rad + t * (max_elevation_rad - min_elevation_rad);
}

std::optional<OmniPixel> OmniCalibration::Project(const OmniRay& ray) const {
  if (ray.elevation_rad < min_elevation_rad || ray.elevation_rad > max_elevation_rad)
    return std::nullopt;
  const double r = RadiusForElevation(ray.elevation_rad);
  const double phi = nose_image_angle_rad + image_direction * ray.bearing_rad;
  return OmniPixel{center_x_px + r * std::cos(phi), center_y_px + r * std::sin(phi)};
}

std::optional<OmniRay> OmniCalibration::Unproject(const OmniPixel& px) const {
  const double du = px.u - center_x_px, dv = px.v - center_y_px;
  const auto elev = ElevationForRadius(std::hypot(du, dv));
  if (!elev) return std::nullopt;
  const double phi = std::atan2(dv, du);
  return OmniRay{WrapPi(image_direction * (phi - nose_image_angle_rad)), *elev};
}

}  // namespace omninav
