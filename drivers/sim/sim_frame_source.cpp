#include "drivers/sim/sim_frame_source.h"

#include <cerrno>

namespace omninav::sim {

SimFrameSource::SimFrameSource(const World& world, OmniCalibration calibration,
                               OmniRenderOptions options, Clock& clock, Duration frame_period,
                               SceneFn scene_fn)
    : renderer_(world, calibration, options),
      clock_(clock),
      period_(frame_period),
      scene_fn_(std::move(scene_fn)) {}

Status SimFrameSource::start() {
  if (period_ <= Duration::zero())
    return Status::Invalid("sim camera: frame period must be positive");
  if (!scene_fn_) return Status::Invalid("sim camera: no scene callback");
  started_ = true;
  next_due_ = clock_.now() + period_;
  return Status::Ok();
}

void SimFrameSource::stop() {
  started_ = false;
}

Status SimFrameSource::next(Frame& out, Duration timeout) {
  if (!started_) return Status(EAGAIN, "sim camera: not started");
  const Timestamp now = clock_.now();
  if (next_due_ > now) {
    if (next_due_ > now + timeout) {
      // Wait out the timeout on the same clock, then report nothing arrived.
      if (!clock_.sleep_until(now + timeout))
        return Status(ECANCELED, "sim camera: clock shut down");
      return Status(ETIMEDOUT, "sim camera: no frame within the timeout");
    }
    if (!clock_.sleep_until(next_due_)) return Status(ECANCELED, "sim camera: clock shut down");
  }
  // Skip the frames whose time has passed without being read.
  const Timestamp t = clock_.now();
  const int64_t late = (t - next_due_) / period_;
  const Timestamp due = next_due_ + late * period_;
  sequence_ += static_cast<uint64_t>(late) + 1;
  next_due_ = due + period_;
  Pose2D pose;
  SceneState scene;
  if (Status s = scene_fn_(due, pose, scene); !s.ok()) return s;
  if (Status s = renderer_.Render(pose, scene, out.image); !s.ok()) return s;
  out.stamp = due;
  out.sequence = sequence_;
  return Status::Ok();
}

}  // namespace omninav::sim
