#include "daemon/runtime/robot_stereo.h"

#include <thread>

#include "drivers/base/log.h"

namespace omninav {
namespace {
constexpr const char* kLog = "stereo";
}

obstacle::StereoCalibration StereoCalibrationFromConfig(const StereoConfig& c) {
  obstacle::StereoCalibration k;
  k.fx_px = k.fy_px = c.focal_length_px;
  k.cx_px = (c.width_px - 1) / 2.0;
  k.cy_px = (c.height_px - 1) / 2.0;
  k.baseline_m = c.baseline_m;
  k.width_px = c.width_px;
  k.height_px = c.height_px;
  return k;
}

obstacle::StereoHeadMount StereoMountFromConfig(const StereoConfig& c) {
  obstacle::StereoHeadMount m;
  m.pan_axis_x_m = c.mount_forward_m;
  m.tilt_axis_height_m = c.mount_height_m;
  m.camera_left_m = c.baseline_m / 2;  // the pair is centred on the head
  return m;
}

sim::StereoOptions SimStereoOptionsFromConfig(const StereoConfig& c) {
  sim::StereoOptions so;
  so.baseline_m = c.baseline_m;
  so.height_m = c.mount_height_m;
  so.tilt_rad = c.tilt_rad;
  so.mount_forward_m = c.mount_forward_m;
  so.intrinsics.width_px = c.width_px;
  so.intrinsics.height_px = c.height_px;
  so.intrinsics.fx_px = so.intrinsics.fy_px = c.focal_length_px;
  so.intrinsics.cx_px = (c.width_px - 1) / 2.0;
  so.intrinsics.cy_px = (c.height_px - 1) / 2.0;
  return so;
}

Result<obstacle::StereoObstacleParams> StereoParamsFromConfig(const StereoConfig& c) {
  obstacle::StereoObstacleParams p;
  p.disparity.num_disparities_px = c.num_disparities;
  p.disparity.block_size_px = c.block_size;
  p.max_range_m = c.max_range_m;
  p.grid.cell_m = c.grid_cell_m;
  p.grid.decay_time_constant_s = c.grid_decay_s;
  if (Status s = p.Validate(); !s.ok()) return Status::Invalid("[stereo]: " + s.message());
  if (Status s = StereoCalibrationFromConfig(c).Validate(); !s.ok())
    return Status::Invalid("[stereo]: " + s.message());
  return p;
}

Result<std::unique_ptr<RobotStereo>> RobotStereo::Create(Perception& p, FrameSource& left,
                                                         FrameSource& right, const StereoConfig& c,
                                                         PanFn measured_pan) {
  auto params = StereoParamsFromConfig(c);
  if (!params) return params.take_status();
  return std::unique_ptr<RobotStereo>(
      new RobotStereo(p, left, right, c, *params, std::move(measured_pan)));
}

RobotStereo::RobotStereo(Perception& p, FrameSource& left, FrameSource& right,
                         const StereoConfig& c, const obstacle::StereoObstacleParams& params,
                         PanFn measured_pan)
    : p_(p),
      pair_(left, right, StereoPairOptions{std::chrono::milliseconds(c.max_skew_ms)}),
      tilt_rad_(c.tilt_rad),
      mapper_(StereoCalibrationFromConfig(c), StereoMountFromConfig(c), params),
      measured_pan_(std::move(measured_pan)) {}

void RobotStereo::Run() {
  // Like the omni camera: an absent pair is retried every second; the daemon runs without an
  // obstacle grid (the state machine treats a stale one as it must) until it appears.
  for (Status s = pair_.start(); !s.ok(); s = pair_.start()) {
    static LogCounter absent;
    if (absent.first())
      OMNI_ERR(kLog, "stereo pair: %s; no obstacle grid, retrying", s.ToString().c_str());
    for (int i = 0; i < 10; ++i) {
      if (stop_.load(std::memory_order_acquire)) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  StereoFrame f;
  LogCounter errors;
  while (!stop_.load(std::memory_order_acquire)) {
    Status s = pair_.next(f, std::chrono::milliseconds(200));
    if (s.code() == ETIMEDOUT) continue;
    if (s.code() == ECANCELED) break;
    if (s.ok()) {
      const ControlView view = p_.view.read().value_or(ControlView{});
      std::optional<double> pan = measured_pan_ ? measured_pan_() : std::nullopt;
      const obstacle::HeadAngles head{pan.value_or(view.pan_rad), tilt_rad_};
      s = mapper_.Process(f.left.image, f.right.image, head, view.odom, f.left.stamp);
    }
    if (s.ok()) {
      p_.obstacles.write(mapper_.Snapshot());
      pairs_.fetch_add(1, std::memory_order_relaxed);
    } else if (errors.first()) {
      OMNI_WARN(kLog, "stereo pair: %s", s.ToString().c_str());
    }
  }
  pair_.stop();
}

}  // namespace omninav
