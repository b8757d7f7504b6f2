// Error mapping for camera drivers: errno -> a Status whose message says what to check.
//
// Every failing open/ioctl/poll/mmap in drivers/camera goes through CameraError so that a missing
// device, a busy one, a permission problem and a disconnect read differently in the log.
//
// Thread-safety: pure functions; any thread.
#pragma once

#include <string>

#include "drivers/base/status.h"

namespace omninav {

// `err` is errno or -errno; `device` the node or selector; `what` the operation ("open",
// "VIDIOC_S_FMT", ...). The Status code is the positive errno.
Status CameraError(int err, const std::string& device, const std::string& what);

// Errors after which the open fd is useless and the device has to be reopened: it was unplugged
// (ENODEV, ENXIO), its queue was killed (EIO, EPIPE), or the fd went bad (EBADF).
bool IsDeviceLost(int err);

}  // namespace omninav
