#include "drivers/sim/stereo_renderer.h"

#include <cmath>

#include "drivers/sim/noise.h"

namespace omninav::sim {

StereoRenderer::StereoRenderer(const World& world, StereoOptions options)
    : world_(world), opt_(options), caster_(world), noise_(GaussianTable()) {}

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
  if (Status s = RenderOne(axis - right * half, yaw, light->second, scene.noise_seed, out.left,
                           &out.left_depth_m);
      !s.ok())
    return s;
  return RenderOne(axis + right * half, yaw, light->second, scene.noise_seed ^ 0x5bd1e995ull,
                   out.right, nullptr);
}

Status StereoRenderer::RenderOne(Vec2 c, double yaw, const Light& light, uint64_t noise_seed,
                                 cv::Mat& image, cv::Mat* depth) {
  const auto& in = opt_.intrinsics;
  image.create(in.height_px, in.width_px, CV_8UC3);
  if (depth) depth->create(in.height_px, in.width_px, CV_32F);
  // Camera axes in the world: forward pitched down by tilt, right horizontal, down = fwd x right.
  const double ct = std::cos(opt_.tilt_rad), st = std::sin(opt_.tilt_rad);
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  const double fwd[3] = {cy * ct, sy * ct, -st};
  const double rgt[3] = {sy, -cy, 0};
  const double dwn[3] = {-cy * st, -sy * st, -ct};
  const double base = opt_.exposure * 256.0;
  const float tint[3] = {static_cast<float>(base * light.tint_rgb[2]),
                         static_cast<float>(base * light.tint_rgb[1]),
                         static_cast<float>(base * light.tint_rgb[0])};
  const float log2_angle = static_cast<float>(std::log2(1.0 / in.fx_px));
  const float cam_h = static_cast<float>(opt_.height_m);
  ColumnHits hits;
  SceneCaster::RaySample rs;
  for (int v = 0; v < in.height_px; ++v) {
    uint8_t* row = image.ptr<uint8_t>(v);
    float* drow = depth ? depth->ptr<float>(v) : nullptr;
    const double y = (v - in.cy_px) / in.fy_px;
    for (int u = 0; u < in.width_px; ++u) {
      const double x = (u - in.cx_px) / in.fx_px;
      // Ray = x * right + y * down + forward (unnormalised: its Z component in the camera is 1).
      const double d0 = x * rgt[0] + y * dwn[0] + fwd[0];
      const double d1 = x * rgt[1] + y * dwn[1] + fwd[1];
      const double d2 = x * rgt[2] + y * dwn[2] + fwd[2];
      const double hn = std::hypot(d0, d1);
      uint8_t* o = row + 3 * u;
      if (hn < 1e-9) {  // straight down or up
        o[0] = o[1] = o[2] = 0;
        if (drow) drow[u] = 0;
        continue;
      }
      const Vec2 dir{d0 / hn, d1 / hn};
      caster_.Cast(c, dir, hits);
      if (!caster_.Trace(hits, c, dir, cam_h, static_cast<float>(d2 / hn), log2_angle, light, rs)) {
        o[0] = o[1] = o[2] = 0;
        if (drow) drow[u] = 0;
        continue;
      }
      for (int ch = 0; ch < 3; ++ch) {
        const int val =
            static_cast<int>(static_cast<float>(rs.texel[ch]) * rs.light * tint[ch]) >> 8;
        o[ch] = static_cast<uint8_t>(val > 255 ? 255 : val);
      }
      if (drow)
        drow[u] = static_cast<float>(static_cast<double>(rs.t_m) /
                                     hn);  // horizontal distance -> camera Z
    }
  }
  AddNoise(noise_, noise_seed, opt_.noise_stddev_dn, image.ptr<uint8_t>(0), image.total() * 3);
  return Status::Ok();
}

}  // namespace omninav::sim
