#include "drivers/camera/camera_error.h"

#include <cerrno>
#include <cstring>

namespace omninav {

Status CameraError(int err, const std::string& device, const std::string& what) {
  if (err < 0) err = -err;
  if (err == 0) err = EIO;
  const std::string where = "camera " + device + ": " + what + ": ";
  const char* hint = nullptr;
  switch (err) {
    case ENOENT:
      hint = "no such device node (is the camera plugged in? see /dev/v4l/by-id)";
      break;
    case EACCES:
    case EPERM:
      hint = "permission denied (is the user in the 'video' group?)";
      break;
    case EBUSY:
      hint = "device busy (another process holds it, or it has no signal yet)";
      break;
    case ENODEV:
    case ENXIO:
      hint = "device disconnected";
      break;
    case ENOTTY:
      hint = "not a V4L2 device (the ioctl is not supported)";
      break;
    case ETIMEDOUT:
      hint = "no frame in time";
      break;
    case ENOMEM:
      hint = "out of memory for the buffers (ask for fewer or smaller ones)";
      break;
    default:
      break;
  }
  return {err, where + (hint ? hint : std::strerror(err))};
}

bool IsDeviceLost(int err) {
  if (err < 0) err = -err;
  return err == ENODEV || err == ENXIO || err == EIO || err == EPIPE || err == EBADF;
}

}  // namespace omninav
