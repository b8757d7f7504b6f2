#include "drivers/sim/omni_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "drivers/sim/noise.h"

namespace omninav::sim {

OmniRay TrueRay(const Pose2D& pose, double mirror_height_m, double x_m, double y_m, double z_m) {
  const double dx = x_m - pose.x_m, dy = y_m - pose.y_m;
  return OmniRay{WrapPi(std::atan2(dy, dx) - pose.heading_rad),
                 std::atan2(z_m - mirror_height_m, std::hypot(dx, dy))};
}

OmniRenderer::OmniRenderer(const World& world, OmniCalibration calibration,
                           OmniRenderOptions options)
    : world_(world), calib_(calibration), opt_(options), caster_(world) {
  calib_status_ = calib_.Validate();
  if (calib_status_.ok() && (opt_.bearing_columns < 16 || opt_.bearing_columns > 65535))
    calib_status_ = Status::Invalid("omni renderer: bearing_columns must be 16-65535");
  if (calib_status_.ok()) Precompute();
  noise_ = GaussianTable();
}

void OmniRenderer::Precompute() {
  const int w = calib_.image_width_px, h = calib_.image_height_px;
  const int n = opt_.bearing_columns;
  background_.assign(static_cast<size_t>(w) * h * 3, static_cast<uint8_t>(opt_.frame_dn));
  ring_.clear();
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const auto ray = calib_.Unproject({static_cast<double>(u), static_cast<double>(v)});
      const size_t off = (static_cast<size_t>(v) * w + u) * 3;
      if (!ray) {
        const double r = std::hypot(u - calib_.center_x_px, v - calib_.center_y_px);
        if (r < calib_.inner_radius_px) std::memset(&background_[off], opt_.hub_dn, 3);
        continue;
      }
      // Angular footprint: the larger of the tangential (1 / radius) and radial extents.
      const double r = std::hypot(u - calib_.center_x_px, v - calib_.center_y_px);
      const auto e_hi = calib_.ElevationForRadius(std::min(r + 0.5, calib_.outer_radius_px));
      const auto e_lo = calib_.ElevationForRadius(std::max(r - 0.5, calib_.inner_radius_px));
      const double radial = (e_hi && e_lo) ? std::abs(*e_hi - *e_lo) : 0.0;
      const double angle = std::max(1.0 / std::max(r, 1.0), radial);
      int col = static_cast<int>(std::lround((ray->bearing_rad + kPi) / (2 * kPi) * n)) % n;
      ring_.push_back({static_cast<int32_t>(off), static_cast<uint16_t>(col),
                       static_cast<float>(std::tan(ray->elevation_rad)),
                       static_cast<float>(std::log2(angle))});
    }
  columns_.resize(static_cast<size_t>(n));
  column_dir_.resize(static_cast<size_t>(n));
}

Status OmniRenderer::Render(const Pose2D& pose, const SceneState& scene, cv::Mat& out) {
  if (!calib_status_.ok()) return calib_status_;
  const auto light_it = world_.lights.find(scene.light);
  if (light_it == world_.lights.end())
    return Status::Invalid("omni renderer: world " + world_.name + " has no light \"" +
                           scene.light + "\"");
  const Light& light = light_it->second;
  const LightField& field = caster_.Field(scene.light, light);
  const int w = calib_.image_width_px, h = calib_.image_height_px;
  if (out.rows != h || out.cols != w || out.type() != CV_8UC3 || !out.isContinuous())
    out.create(h, w, CV_8UC3);
  uint8_t* img = out.ptr<uint8_t>(0);

  caster_.SetPeople(scene.people);
  const Vec2 origin{pose.x_m, pose.y_m};
  const int n = opt_.bearing_columns;
  for (int c = 0; c < n; ++c) {
    const double a = pose.heading_rad + (2 * kPi * c) / n - kPi;
    column_dir_[static_cast<size_t>(c)] = {std::cos(a), std::sin(a)};
    caster_.Cast(origin, column_dir_[static_cast<size_t>(c)], field,
                 columns_[static_cast<size_t>(c)]);
  }

  // Per-channel light in 1/256 units (BGR order), exposure included.
  const double base = opt_.exposure * 256.0;
  const float tint[3] = {static_cast<float>(base * light.tint_rgb[2]),
                         static_cast<float>(base * light.tint_rgb[1]),
                         static_cast<float>(base * light.tint_rgb[0])};
  std::memcpy(img, background_.data(), background_.size());
  const float cam_h = static_cast<float>(calib_.mirror_height_m);
  SceneCaster::RaySample rs;
  for (const RingPixel& px : ring_) {
    if (!caster_.Trace(columns_[px.column], origin, column_dir_[px.column], cam_h, px.tan_elevation,
                       px.log2_angle, field, rs))
      continue;  // into the void (open worlds): stays dark
    const uint8_t* texel = rs.texel;
    const float k = rs.light;
    uint8_t* o = img + px.offset;
    for (int ch3 = 0; ch3 < 3; ++ch3) {
      const int v = static_cast<int>(static_cast<float>(texel[ch3]) * k * tint[ch3]) >> 8;
      o[ch3] = static_cast<uint8_t>(v > 255 ? 255 : v);
    }
  }
  AddNoise(noise_, scene.noise_seed, opt_.noise_stddev_dn, img, static_cast<size_t>(w) * h * 3);
  return Status::Ok();
}

}  // namespace omninav::sim
