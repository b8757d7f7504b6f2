// SimFrameSource: a FrameSource that renders the simulated omnidirectional camera on demand.
//
// Frames are due every `frame_period` on the given Clock (a SimClock in simulation, so frames
// follow simulated time). next() sleeps on the clock until the next due time (at most `timeout`),
// asks the callback for the robot pose and scene at that instant, renders and stamps the frame
// with that due time on the clock (the instant the exposure ended). When the caller is late by
// several periods, the missed frames are skipped and the sequence number jumps by as many (gaps
// mean dropped frames, as with V4L2).
//
// Thread-safety: like every FrameSource, one capture thread calls start()/stop()/next(). The
// callback runs on that thread and must be safe to call from it (e.g. read a Latest<Pose2D>).
#pragma once

#include <functional>

#include "drivers/base/clock.h"
#include "drivers/camera/frame_source.h"
#include "drivers/sim/omni_renderer.h"

namespace omninav::sim {

class SimFrameSource final : public FrameSource {
 public:
  // Fills pose and scene for the exposure at `stamp`; a non-OK status fails that next() call.
  using SceneFn = std::function<Status(Timestamp stamp, Pose2D& pose, SceneState& scene)>;

  SimFrameSource(const World& world, OmniCalibration calibration, OmniRenderOptions options,
                 Clock& clock, Duration frame_period, SceneFn scene_fn);

  Status start() override;
  void stop() override;
  // EAGAIN if not started, ETIMEDOUT when the next frame is not due within `timeout`, ECANCELED
  // when the clock shut down, or the callback's / renderer's error.
  Status next(Frame& out, Duration timeout) override;

 private:
  OmniRenderer renderer_;
  Clock& clock_;
  Duration period_;
  SceneFn scene_fn_;
  bool started_ = false;
  Timestamp next_due_{0};
  uint64_t sequence_ = 0;
};

}  // namespace omninav::sim
