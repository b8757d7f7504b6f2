#include "drivers/sim/stereo_renderer.h"

#include <algorithm>
#include <cmath>

#include "drivers/sim/noise.h"

namespace omninav::sim {

StereoRenderer::StereoRenderer(const World& world, StereoOptions options)
    : world_(world), opt_(options), caster_(world), noise_(GaussianTable()) {
  const auto& in = opt_.intrinsics;
  if (in.width_px <= 0 || in.height_px <= 0 || in.fx_px <= 0 || in.fy_px <= 0 ||
      opt_.baseline_m <= 0 || opt_.height_m <= 0 || opt_.height_m >= world_.wall_height_m)
    status_ =
        Status::Invalid("stereo renderer: invalid options (sizes, focal, baseline or height)");
  else
    Precompute();
}

void StereoRenderer::Precompute() {
  const auto& in = opt_.intrinsics;
  const double ct = std::cos(opt_.tilt_rad), st = std::sin(opt_.tilt_rad);
  // In the head frame (forward horizontal f, right r, up), the ray through (x, y) on the normalised
  // image plane is x * right + y * down + forward with forward = (ct, 0, -st), down = (-st, 0,
  // -ct).
  std::vector<double> bearing(static_cast<size_t>(in.width_px) * static_cast<size_t>(in.height_px));
  double lo = 1e9, hi = -1e9;
  rays_.resize(bearing.size());
  for (int v = 0; v < in.height_px; ++v)
    for (int u = 0; u < in.width_px; ++u) {
      const double x = (u - in.cx_px) / in.fx_px, y = (v - in.cy_px) / in.fy_px;
      const double f = ct - y * st, z = -(y * ct + st);
      const double hn = std::hypot(f, x);
      const size_t i =
          static_cast<size_t>(v) * static_cast<size_t>(in.width_px) + static_cast<size_t>(u);
      rays_[i].valid = hn > 1e-9;
      rays_[i].tan_elevation = rays_[i].valid ? static_cast<float>(z / hn) : 0.f;
      rays_[i].inv_horizontal = rays_[i].valid ? static_cast<float>(1.0 / hn) : 0.f;
      bearing[i] = std::atan2(-x, f);
      if (rays_[i].valid) lo = std::min(lo, bearing[i]), hi = std::max(hi, bearing[i]);
    }
  const int n = std::clamp(4 * in.width_px, 16, 65535);
  bin_bearing_.resize(static_cast<size_t>(n));
  for (int b = 0; b < n; ++b) bin_bearing_[static_cast<size_t>(b)] = lo + (hi - lo) * b / (n - 1);
  for (size_t i = 0; i < rays_.size(); ++i)
    rays_[i].bin = static_cast<uint16_t>(std::clamp(
        std::lround((bearing[i] - lo) / (hi - lo) * (n - 1)), 0L, static_cast<long>(n - 1)));
  bins_.resize(static_cast<size_t>(n));
  bin_dir_.resize(static_cast<size_t>(n));
}

Status StereoRenderer::Render(const Pose2D& pose, double pan_rad, const SceneState& scene,
                              StereoFrame& out) {
  const auto& in = opt_.intrinsics;
  if (in.width_px <= 0 || in.height_px <= 0 || in.fx_px <= 0 || in.fy_px <= 0 ||
      opt_.baseline_m <= 0 || opt_.height_m <= 0 || opt_.height_m >= world_.wall_height_m)
    return Status::Invalid("stereo renderer: invalid options (sizes, focal, baseline or height)");
  const auto light = world_.lights.find(scene.light);
  if (light == world_.lights.end())
    return Status::Invalid("stereo renderer: world " + world_.name + " has no light \"" +
                           scene.light + "\"");
  caster_.SetPeople(scene.people);
  const double yaw = pose.heading_rad + pan_rad;
  const Vec2 axis =
      Vec2{pose.x_m, pose.y_m} +
      Vec2{std::cos(pose.heading_rad), std::sin(pose.heading_rad)} * opt_.mount_forward_m;
  const Vec2 right{std::sin(yaw), -std::cos(yaw)};
  const double half = opt_.baseline_m / 2;
  if (Status s = RenderOne(axis - right * half, yaw, scene.light, light->second, scene.noise_seed,
                           out.left, &out.left_depth_m);
      !s.ok())
    return s;
  return RenderOne(axis + right * half, yaw, scene.light, light->second,
                   scene.noise_seed ^ 0x5bd1e995ull, out.right, nullptr);
}

Status StereoRenderer::RenderOne(Vec2 c, double yaw, const std::string& light_name,
                                 const Light& light, uint64_t noise_seed, cv::Mat& image,
                                 cv::Mat* depth) {
  const auto& in = opt_.intrinsics;
  image.create(in.height_px, in.width_px, CV_8UC3);
  if (depth) depth->create(in.height_px, in.width_px, CV_32F);
  const double base = opt_.exposure * 256.0;
  const float tint[3] = {static_cast<float>(base * light.tint_rgb[2]),
                         static_cast<float>(base * light.tint_rgb[1]),
                         static_cast<float>(base * light.tint_rgb[0])};
  const float log2_angle = static_cast<float>(std::log2(1.0 / in.fx_px));
  const float cam_h = static_cast<float>(opt_.height_m);
  const LightField& field = caster_.Field(light_name, light);
  for (size_t b = 0; b < bins_.size(); ++b) {
    const double a = yaw + bin_bearing_[b];
    bin_dir_[b] = {std::cos(a), std::sin(a)};
    caster_.Cast(c, bin_dir_[b], field, bins_[b]);
  }
  SceneCaster::RaySample rs;
  uint8_t* img = image.ptr<uint8_t>(0);
  float* dep = depth ? depth->ptr<float>(0) : nullptr;
  for (size_t i = 0; i < rays_.size(); ++i) {
    const PixelRay& r = rays_[i];
    uint8_t* o = img + 3 * i;
    if (!r.valid || !caster_.Trace(bins_[r.bin], c, bin_dir_[r.bin], cam_h, r.tan_elevation,
                                   log2_angle, field, rs)) {
      o[0] = o[1] = o[2] = 0;
      if (dep) dep[i] = 0;
      continue;
    }
    for (int ch = 0; ch < 3; ++ch) {
      const int val = static_cast<int>(static_cast<float>(rs.texel[ch]) * rs.light * tint[ch]) >> 8;
      o[ch] = static_cast<uint8_t>(val > 255 ? 255 : val);
    }
    if (dep) dep[i] = rs.t_m * r.inv_horizontal;
  }
  AddNoise(noise_, noise_seed, opt_.noise_stddev_dn, image.ptr<uint8_t>(0), image.total() * 3);
  return Status::Ok();
}

}  // namespace omninav::sim
