#include "drivers/camera/v4l2_output.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "drivers/camera/camera_error.h"
#include "drivers/camera/device_locator.h"

namespace omninav {
namespace {

int Ioctl(int fd, unsigned long request, void* arg) {
  int r;
  do r = ::ioctl(fd, request, arg);
  while (r < 0 && errno == EINTR);
  return r < 0 ? -errno : 0;
}

// Bytes per pixel of the packed raw formats; 0 for compressed ones.
int BytesPerPixel(uint32_t fourcc) {
  if (fourcc == kFourCCBgr24 || fourcc == kFourCCRgb24) return 3;
  if (fourcc == kFourCCYuyv || fourcc == kFourCCUyvy) return 2;
  if (fourcc == kFourCCGrey) return 1;
  return 0;
}

}  // namespace

Status V4l2Output::open() {
  close();
  frames_written_ = 0;
  if (options_.width_px <= 0 || options_.height_px <= 0)
    return Status::Invalid("camera output: frame size must be positive");
  const int bpp = BytesPerPixel(options_.fourcc);
  if (bpp == 0 && options_.fourcc != kFourCCMjpeg && options_.fourcc != kFourCCJpeg)
    return Status::Invalid("camera output: unsupported pixel format " +
                           FourCCToString(options_.fourcc));
  auto selector = DeviceSelector::Parse(options_.device);
  if (!selector) return selector.take_status();
  auto path = ResolveDevice(*selector, V4L2_CAP_VIDEO_OUTPUT);
  if (!path) return path.take_status();
  path_ = *path;

  UniqueFd fd(::open(path_.c_str(), O_RDWR | O_CLOEXEC));
  if (!fd) return CameraError(errno, path_, "open for output");
  v4l2_capability cap{};
  if (int r = Ioctl(fd.get(), VIDIOC_QUERYCAP, &cap); r < 0)
    return CameraError(r, path_, "VIDIOC_QUERYCAP");
  const uint32_t caps =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_OUTPUT))
    return Status(ENOTTY, "camera output " + path_ + ": not a video output node");
  if (!(caps & V4L2_CAP_READWRITE))
    return Status(ENOTTY, "camera output " + path_ + ": no write() I/O");

  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
  fmt.fmt.pix.width = static_cast<uint32_t>(options_.width_px);
  fmt.fmt.pix.height = static_cast<uint32_t>(options_.height_px);
  fmt.fmt.pix.pixelformat = options_.fourcc;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  fmt.fmt.pix.colorspace = V4L2_COLORSPACE_SRGB;
  if (bpp > 0) {
    fmt.fmt.pix.bytesperline = static_cast<uint32_t>(options_.width_px * bpp);
    fmt.fmt.pix.sizeimage = fmt.fmt.pix.bytesperline * static_cast<uint32_t>(options_.height_px);
  } else {
    // JPEG: room for an incompressible frame.
    fmt.fmt.pix.sizeimage = static_cast<uint32_t>(options_.width_px * options_.height_px * 3);
  }
  if (int r = Ioctl(fd.get(), VIDIOC_S_FMT, &fmt); r < 0)
    return CameraError(r, path_, "VIDIOC_S_FMT (output " + FourCCToString(options_.fourcc) + ")");
  if (fmt.fmt.pix.pixelformat != options_.fourcc ||
      fmt.fmt.pix.width != static_cast<uint32_t>(options_.width_px) ||
      fmt.fmt.pix.height != static_cast<uint32_t>(options_.height_px))
    return Status::Invalid(
        "camera output " + path_ + ": asked for " + FourCCToString(options_.fourcc) + " " +
        std::to_string(options_.width_px) + "x" + std::to_string(options_.height_px) +
        ", the driver set " + FourCCToString(fmt.fmt.pix.pixelformat) + " " +
        std::to_string(fmt.fmt.pix.width) + "x" + std::to_string(fmt.fmt.pix.height));
  bytes_per_line_ = fmt.fmt.pix.bytesperline;
  frame_bytes_ = fmt.fmt.pix.sizeimage;
  if (bpp > 0 && bytes_per_line_ != static_cast<uint32_t>(options_.width_px * bpp))
    return Status::Invalid("camera output " + path_ + ": the driver wants padded rows (" +
                           std::to_string(bytes_per_line_) + " bytes), not supported");
  fd_ = std::move(fd);
  return Status::Ok();
}

Status V4l2Output::write(const cv::Mat& image) {
  if (!fd_) return Status(EBADF, "camera output " + options_.device + ": not open");
  const int bpp = BytesPerPixel(options_.fourcc);
  if (bpp == 0) {
    if (image.type() != CV_8UC1 || image.rows != 1 || !image.isContinuous())
      return Status::Invalid("camera output: a JPEG frame must be one continuous row of bytes");
    return write_bytes(image.data, image.total());
  }
  const int want_type = bpp == 3 ? CV_8UC3 : bpp == 2 ? CV_8UC2 : CV_8UC1;
  if (image.type() != want_type || image.cols != options_.width_px ||
      image.rows != options_.height_px)
    return Status::Invalid(
        "camera output " + path_ + ": frame is " + std::to_string(image.cols) + "x" +
        std::to_string(image.rows) + " type " + std::to_string(image.type()) +
        ", the device takes " + std::to_string(options_.width_px) + "x" +
        std::to_string(options_.height_px) + " type " + std::to_string(want_type));
  if (image.isContinuous()) return write_bytes(image.data, image.total() * image.elemSize());
  const cv::Mat copy = image.clone();
  return write_bytes(copy.data, copy.total() * copy.elemSize());
}

Status V4l2Output::write_bytes(const void* data, size_t size) {
  if (!fd_) return Status(EBADF, "camera output " + options_.device + ": not open");
  if (size == 0 || size > frame_bytes_)
    return Status::Invalid("camera output " + path_ + ": frame of " + std::to_string(size) +
                           " bytes (the device takes up to " + std::to_string(frame_bytes_) + ")");
  // One write(2) is one frame for v4l2loopback; a short write would split a frame, so it is an
  // error rather than something to continue.
  ssize_t n;
  do n = ::write(fd_.get(), data, size);
  while (n < 0 && errno == EINTR);
  if (n < 0) return CameraError(errno, path_, "write");
  if (static_cast<size_t>(n) != size)
    return Status(EIO, "camera output " + path_ + ": short write (" + std::to_string(n) + " of " +
                           std::to_string(size) + " bytes)");
  ++frames_written_;
  return Status::Ok();
}

}  // namespace omninav
