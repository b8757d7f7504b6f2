// FrameSource: anything that delivers camera images with monotonic timestamps — a V4L2 device,
// the simulator's renderer, a replay.
//
// Thread-safety: start()/stop()/next() from one capture thread; the object is not shared.
#pragma once

#include <opencv2/core/mat.hpp>

#include "drivers/base/status.h"
#include "drivers/base/time.h"

namespace omninav {

struct Frame {
  cv::Mat image;          // BGR8 (or GRAY8 where the source says so)
  Timestamp stamp{0};     // when the exposure ended, on the source's clock (monotonic or sim)
  uint64_t sequence = 0;  // driver sequence; gaps mean dropped frames
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual Status start() = 0;
  virtual void stop() = 0;
  // Waits up to `timeout` for the next frame and fills `out` (reusing its buffer where possible).
  // ETIMEDOUT when nothing arrived, ENODEV when the device went away (the caller may reopen).
  virtual Status next(Frame& out, Duration timeout) = 0;
};

}  // namespace omninav
