// RobotStereo: robot mode's obstacle thread — the stereo pair on V4L2 (two FrameSources paired by
// timestamp, StereoPairSource) -> SGBM disparity -> robot-frame points through the head's angles
// -> the local occupancy grid (nav/obstacle StereoObstacleMapper) -> Latest<ObstacleSnapshot>.
//
// The head's pan is the measured one (the pan drive's encoder, from `measured_pan`) when known,
// else the control thread's commanded pan (ControlView); the tilt and the mount come from
// [stereo]. The pair is assumed rectified (row-aligned), as the config's single focal length and
// baseline describe.
//
// Thread-safety: Run() on the stereo thread; RequestStop(), pairs() from any thread.
// `measured_pan` runs on the stereo thread.
#pragma once

#include <atomic>
#include <functional>
#include <optional>

#include "daemon/config/config.h"
#include "daemon/runtime/perception.h"
#include "drivers/camera/frame_source.h"
#include "drivers/camera/stereo_pair.h"
#include "drivers/sim/stereo_renderer.h"
#include "nav/obstacle/stereo_obstacles.h"

namespace omninav {

obstacle::StereoCalibration StereoCalibrationFromConfig(const StereoConfig& c);
obstacle::StereoHeadMount StereoMountFromConfig(const StereoConfig& c);
// The simulated pair that a [stereo] section describes (omninav-simcam, tests).
sim::StereoOptions SimStereoOptionsFromConfig(const StereoConfig& c);
// Fails with a message naming [stereo] when the geometry or the SGBM settings are unusable.
Result<obstacle::StereoObstacleParams> StereoParamsFromConfig(const StereoConfig& c);

class RobotStereo {
 public:
  using PanFn = std::function<std::optional<double>()>;
  // `left`, `right` must outlive the worker. Fails on an unusable [stereo] section.
  static Result<std::unique_ptr<RobotStereo>> Create(Perception& p, FrameSource& left,
                                                     FrameSource& right, const StereoConfig& c,
                                                     PanFn measured_pan = {});

  void Run();
  void RequestStop() { stop_.store(true, std::memory_order_release); }
  uint64_t pairs() const { return pairs_.load(std::memory_order_relaxed); }

 private:
  RobotStereo(Perception& p, FrameSource& left, FrameSource& right, const StereoConfig& c,
              const obstacle::StereoObstacleParams& params, PanFn measured_pan);

  Perception& p_;
  StereoPairSource pair_;
  double tilt_rad_;
  obstacle::StereoObstacleMapper mapper_;
  PanFn measured_pan_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> pairs_{0};
};

}  // namespace omninav
