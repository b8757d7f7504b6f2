#include "drivers/camera/v4l2_camera.h"

#include <fcntl.h>
#include <libv4l2.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "drivers/base/log.h"
#include "drivers/base/unique_fd.h"
#include "drivers/camera/camera_error.h"
#include "drivers/camera/device_locator.h"

namespace omninav {
namespace {

constexpr const char* kLog = "camera";

Timestamp MonoNow() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return Timestamp{static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec};
}

void SleepUntil(Timestamp t) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t.count() / 1000000000LL);
  ts.tv_nsec = static_cast<long>(t.count() % 1000000000LL);
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// ioctl through libv4l2 (after v4l2_fd_open) or straight to the driver; -errno on failure.
int LibIoctl(int fd, unsigned long request, void* arg) {
  int r;
  do r = ::v4l2_ioctl(fd, request, arg);
  while (r < 0 && errno == EINTR);
  return r < 0 ? -errno : 0;
}
int RawIoctl(int fd, unsigned long request, void* arg) {
  int r;
  do r = ::ioctl(fd, request, arg);
  while (r < 0 && errno == EINTR);
  return r < 0 ? -errno : 0;
}

std::vector<DeviceFormat> EnumerateFormats(int fd) {
  std::vector<DeviceFormat> out;
  for (uint32_t i = 0;; ++i) {
    v4l2_fmtdesc d{};
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (RawIoctl(fd, VIDIOC_ENUM_FMT, &d) < 0) break;
    DeviceFormat f;
    f.fourcc = d.pixelformat;
    f.description =
        std::string(reinterpret_cast<const char*>(d.description),
                    strnlen(reinterpret_cast<const char*>(d.description), sizeof(d.description)));
    f.compressed = (d.flags & V4L2_FMT_FLAG_COMPRESSED) != 0;
    f.emulated = (d.flags & V4L2_FMT_FLAG_EMULATED) != 0;
    for (uint32_t j = 0;; ++j) {
      v4l2_frmsizeenum s{};
      s.index = j;
      s.pixel_format = d.pixelformat;
      if (RawIoctl(fd, VIDIOC_ENUM_FRAMESIZES, &s) < 0) break;
      if (s.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
        f.sizes.push_back(FrameSizeRange::Discrete(static_cast<int>(s.discrete.width),
                                                   static_cast<int>(s.discrete.height)));
      } else {
        const auto& w = s.stepwise;
        f.sizes.push_back({static_cast<int>(w.min_width), static_cast<int>(w.max_width),
                           std::max(1, static_cast<int>(w.step_width)),
                           static_cast<int>(w.min_height), static_cast<int>(w.max_height),
                           std::max(1, static_cast<int>(w.step_height))});
        break;  // stepwise/continuous is a single entry
      }
    }
    out.push_back(std::move(f));
  }
  return out;
}

std::string Ms(Duration d) {
  return std::to_string(static_cast<long long>(ToMillis(d))) + " ms";
}

}  // namespace

V4l2Camera::V4l2Camera(V4l2CameraOptions options) : options_(std::move(options)) {}

V4l2Camera::~V4l2Camera() {
  Close();
}

Status V4l2Camera::start() {
  if (fd_ >= 0) return Status::Ok();
  if (options_.buffer_count < 1 || options_.buffer_count > 32)
    return Status::Invalid("camera: buffer_count must be in [1, 32]");
  Status st = Open();
  if (!st.ok()) return st;
  started_ = true;
  OMNI_INFO(kLog, "%s ('%s', %s): %s %dx%d%s%s, %d buffers", path_.c_str(), info_.card.c_str(),
            info_.bus_info.c_str(), FourCCToString(pixel_format_).c_str(), width_px_, height_px_,
            negotiated_.converted ? " converted by libv4l2 from " : "",
            negotiated_.converted ? FourCCToString(negotiated_.source_fourcc).c_str() : "",
            buffer_count());
  return Status::Ok();
}

void V4l2Camera::stop() {
  Close();
  started_ = false;
}

Status V4l2Camera::Open() {
  auto selector = DeviceSelector::Parse(options_.device);
  if (!selector) return selector.take_status();
  auto path = ResolveDevice(*selector, V4L2_CAP_VIDEO_CAPTURE);
  if (!path) return path.take_status();
  path_ = *path;

  UniqueFd raw(::open(path_.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC));
  if (!raw) return CameraError(errno, path_, "open");
  v4l2_capability cap{};
  if (int r = RawIoctl(raw.get(), VIDIOC_QUERYCAP, &cap); r < 0)
    return r == -ENOTTY || r == -EINVAL
               ? Status(ENOTTY, "camera " + path_ + ": not a V4L2 device (VIDIOC_QUERYCAP)")
               : CameraError(r, path_, "VIDIOC_QUERYCAP");
  info_.path = path_;
  info_.driver.assign(reinterpret_cast<const char*>(cap.driver),
                      strnlen(reinterpret_cast<const char*>(cap.driver), sizeof(cap.driver)));
  info_.card.assign(reinterpret_cast<const char*>(cap.card),
                    strnlen(reinterpret_cast<const char*>(cap.card), sizeof(cap.card)));
  info_.bus_info.assign(reinterpret_cast<const char*>(cap.bus_info),
                        strnlen(reinterpret_cast<const char*>(cap.bus_info), sizeof(cap.bus_info)));
  info_.device_caps =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(info_.device_caps & V4L2_CAP_VIDEO_CAPTURE))
    return Status(ENOTTY, "camera " + path_ + " ('" + info_.card + "'): not a video capture node");
  if (!(info_.device_caps & V4L2_CAP_STREAMING))
    return Status(ENOTTY, "camera " + path_ + " ('" + info_.card + "'): no streaming I/O");

  formats_ = EnumerateFormats(raw.get());
  FormatRequest request;
  request.size = {options_.width_px, options_.height_px};
  request.output = options_.output;
  request.raw_preference = options_.raw_preference;
  auto negotiated = NegotiateFormat(formats_, request);
  if (!negotiated)
    return Status(negotiated.status().code(), negotiated.status().message() + " [" + path_ + "]");
  negotiated_ = *negotiated;

  // From here on libv4l2 owns the fd's I/O (and, with conversion, its buffers).
  const int flags = options_.output == PixelOutput::kRaw ? V4L2_DISABLE_CONVERSION : 0;
  if (::v4l2_fd_open(raw.get(), flags) < 0) return CameraError(errno, path_, "libv4l2 open");
  fd_ = raw.release();

  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = static_cast<uint32_t>(negotiated_.size.width_px);
  fmt.fmt.pix.height = static_cast<uint32_t>(negotiated_.size.height_px);
  fmt.fmt.pix.pixelformat = negotiated_.fourcc;
  fmt.fmt.pix.field = V4L2_FIELD_ANY;
  if (int r = LibIoctl(fd_, VIDIOC_S_FMT, &fmt); r < 0) {
    Close();
    return CameraError(r, path_, "VIDIOC_S_FMT " + FourCCToString(negotiated_.fourcc));
  }
  if (fmt.fmt.pix.pixelformat != negotiated_.fourcc) {
    const std::string got = FourCCToString(fmt.fmt.pix.pixelformat);
    Close();
    return Status::Invalid("camera " + path_ + ": asked for " + FourCCToString(negotiated_.fourcc) +
                           ", the driver set " + got);
  }
  pixel_format_ = fmt.fmt.pix.pixelformat;
  width_px_ = static_cast<int>(fmt.fmt.pix.width);
  height_px_ = static_cast<int>(fmt.fmt.pix.height);
  bytes_per_line_ = fmt.fmt.pix.bytesperline;
  size_image_ = fmt.fmt.pix.sizeimage;
  if (width_px_ <= 0 || height_px_ <= 0) {
    Close();
    return Status(EIO, "camera " + path_ + ": driver set an empty frame size");
  }

  if (options_.frame_rate_hz > 0) {
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    parm.parm.capture.timeperframe.numerator = 1000;
    parm.parm.capture.timeperframe.denominator =
        static_cast<uint32_t>(std::lround(options_.frame_rate_hz * 1000.0));
    // Not every driver can set the rate (v4l2loopback follows its writer): warn, go on.
    if (int r = LibIoctl(fd_, VIDIOC_S_PARM, &parm); r < 0)
      OMNI_WARN(kLog, "%s: cannot set %.1f Hz: %s", path_.c_str(), options_.frame_rate_hz,
                std::strerror(-r));
  }

  v4l2_requestbuffers req{};
  req.count = static_cast<uint32_t>(options_.buffer_count);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (int r = LibIoctl(fd_, VIDIOC_REQBUFS, &req); r < 0) {
    Close();
    return CameraError(r, path_, "VIDIOC_REQBUFS");
  }
  if (req.count < 1) {
    Close();
    return Status(ENOMEM, "camera " + path_ + ": the driver granted no buffers");
  }
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (int r = LibIoctl(fd_, VIDIOC_QUERYBUF, &b); r < 0) {
      Close();
      return CameraError(r, path_, "VIDIOC_QUERYBUF");
    }
    void* addr = ::v4l2_mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_,
                             static_cast<int64_t>(b.m.offset));
    if (addr == MAP_FAILED) {
      const int err = errno;
      Close();
      return CameraError(err, path_, "mmap");
    }
    buffers_.push_back({addr, b.length});
  }
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (int r = LibIoctl(fd_, VIDIOC_QBUF, &b); r < 0) {
      Close();
      return CameraError(r, path_, "VIDIOC_QBUF");
    }
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (int r = LibIoctl(fd_, VIDIOC_STREAMON, &type); r < 0) {
    Close();
    return CameraError(r, path_, "VIDIOC_STREAMON");
  }
  have_sequence_ = false;
  last_frame_at_ = MonoNow();
  return Status::Ok();
}

void V4l2Camera::Close() {
  if (fd_ < 0) return;
  // On a vanished device these fail with ENODEV; the fd and mappings are released regardless.
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  (void)LibIoctl(fd_, VIDIOC_STREAMOFF, &type);
  for (const Mapping& m : buffers_) ::v4l2_munmap(m.addr, m.length);
  buffers_.clear();
  v4l2_requestbuffers req{};
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  (void)LibIoctl(fd_, VIDIOC_REQBUFS, &req);
  ::v4l2_close(fd_);
  fd_ = -1;
}

Status V4l2Camera::Lost(int err, const char* what) {
  Close();
  ++stats_.disconnects;
  next_reopen_at_ = MonoNow();
  OMNI_WARN(kLog, "%s: %s: device lost (%s)%s", path_.c_str(), what,
            std::strerror(err < 0 ? -err : err), options_.reconnect ? ", will reopen" : "");
  return Status(ENODEV, "camera " + path_ + ": " + what + ": device lost (" +
                            std::strerror(err < 0 ? -err : err) + ")");
}

Status V4l2Camera::Reopen(Timestamp deadline) {
  Status last(ENODEV, "camera " + options_.device + ": disconnected");
  for (;;) {
    const Timestamp now = MonoNow();
    if (now >= next_reopen_at_) {
      Status st = Open();
      if (st.ok()) {
        ++stats_.reconnects;
        OMNI_NOTICE(kLog, "%s: reconnected (%s %dx%d)", path_.c_str(),
                    FourCCToString(pixel_format_).c_str(), width_px_, height_px_);
        return Status::Ok();
      }
      ++stats_.reopen_failures;
      last = std::move(st);
      next_reopen_at_ = now + options_.reopen_interval;
    }
    if (MonoNow() >= deadline)
      return Status(ENODEV,
                    "camera " + options_.device + ": still disconnected (" + last.message() + ")");
    SleepUntil(std::min(next_reopen_at_, deadline));
  }
}

Status V4l2Camera::next(Frame& out, Duration timeout) {
  if (!started_) return Status::Invalid("camera " + options_.device + ": next() before start()");
  const Timestamp deadline = MonoNow() + timeout;
  if (fd_ < 0) {
    if (!options_.reconnect)
      return Status(ENODEV, "camera " + path_ + ": disconnected (reconnect is off)");
    Status st = Reopen(deadline);
    if (!st.ok()) return st;
  }
  for (;;) {
    const Timestamp now = MonoNow();
    Timestamp wake = deadline;
    if (options_.stall_timeout > Duration::zero()) {
      const Timestamp stall_at = last_frame_at_ + options_.stall_timeout;
      if (now >= stall_at)
        return Lost(ETIMEDOUT, ("no frame for " + Ms(now - last_frame_at_)).c_str());
      wake = std::min(wake, stall_at);
    }
    // Round up so that a poll never returns just before the deadline and spins.
    const int64_t wait_ns = std::max<int64_t>(0, (wake - now).count());
    const int wait_ms = static_cast<int>(std::min<int64_t>((wait_ns + 999999) / 1000000, 60000));
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, wait_ms);
    if (r < 0) {
      if (errno == EINTR) continue;
      return CameraError(errno, path_, "poll");
    }
    if (r == 0) {
      if (MonoNow() >= deadline) {
        ++stats_.timeouts;
        return Status(ETIMEDOUT, "camera " + path_ + ": no frame within " + Ms(timeout));
      }
      continue;  // woke for the stall check
    }
    bool got = false;
    Status st = Dequeue(out, got);
    if (!st.ok() || got) return st;
    if (p.revents & (POLLERR | POLLHUP | POLLNVAL)) return Lost(EIO, "poll reported an error");
  }
}

Status V4l2Camera::Dequeue(Frame& out, bool& got) {
  got = false;
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  if (int r = LibIoctl(fd_, VIDIOC_DQBUF, &b); r < 0) {
    if (r == -EAGAIN) return Status::Ok();
    if (IsDeviceLost(r)) return Lost(r, "VIDIOC_DQBUF");
    return CameraError(r, path_, "VIDIOC_DQBUF");
  }
  const Timestamp now = MonoNow();
  if (b.index >= buffers_.size()) return Lost(EIO, "driver returned an unknown buffer");
  // QBUF writes the buffer's new (queued) state back into `b`: keep what the frame said first.
  const uint32_t sequence = b.sequence;
  const uint32_t flags = b.flags;
  const timeval stamp = b.timestamp;
  const bool corrupted = (flags & V4L2_BUF_FLAG_ERROR) != 0;
  Status copied = corrupted ? Status::Ok() : CopyOut(buffers_[b.index], b.bytesused, out);
  if (int r = LibIoctl(fd_, VIDIOC_QBUF, &b); r < 0) {
    if (IsDeviceLost(r)) return Lost(r, "VIDIOC_QBUF");
    return CameraError(r, path_, "VIDIOC_QBUF");
  }
  if (corrupted) {
    if (stats_.corrupted++ == 0)
      OMNI_WARN(kLog, "%s: driver flagged a corrupted frame (counting the rest)", path_.c_str());
    return Status::Ok();
  }
  if (!copied.ok()) return copied;

  if (have_sequence_ && sequence > last_sequence_ + 1)
    stats_.dropped += sequence - last_sequence_ - 1;
  have_sequence_ = true;
  last_sequence_ = sequence;

  const int64_t stamp_ns = static_cast<int64_t>(stamp.tv_sec) * 1000000000LL +
                           static_cast<int64_t>(stamp.tv_usec) * 1000LL;
  const bool flagged_monotonic =
      (flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
  const bool plausible = stamp_ns > 0 && stamp_ns <= (now + std::chrono::milliseconds(1)).count() &&
                         now.count() - stamp_ns <= options_.max_stamp_age.count();
  if (stamp_ns > 0 && (flagged_monotonic || plausible)) {
    out.stamp = Timestamp{stamp_ns};
    ++stats_.driver_stamps;
  } else {
    out.stamp = now;
    ++stats_.dequeue_stamps;
  }
  out.sequence = sequence;
  last_frame_at_ = now;
  ++stats_.frames;
  got = true;
  return Status::Ok();
}

Status V4l2Camera::CopyOut(const Mapping& m, uint32_t bytesused, Frame& out) const {
  const auto* src = static_cast<const uint8_t*>(m.addr);
  int type = CV_8UC3;
  size_t row_bytes = static_cast<size_t>(width_px_) * 3;
  const bool packed_rgb = pixel_format_ == kFourCCBgr24 || pixel_format_ == kFourCCRgb24;
  if (options_.output == PixelOutput::kRaw && !packed_rgb) {
    if (pixel_format_ == kFourCCYuyv || pixel_format_ == kFourCCUyvy ||
        pixel_format_ == MakeFourCC('Y', 'V', 'Y', 'U')) {
      type = CV_8UC2;
      row_bytes = static_cast<size_t>(width_px_) * 2;
    } else if (pixel_format_ == kFourCCGrey) {
      type = CV_8UC1;
      row_bytes = static_cast<size_t>(width_px_);
    } else {
      // Compressed or planar: the bytes as they came, one row.
      const size_t n = bytesused ? std::min<size_t>(bytesused, m.length) : 0;
      if (n == 0) return Status(EIO, "camera " + path_ + ": empty buffer");
      out.image.create(1, static_cast<int>(n), CV_8UC1);
      std::memcpy(out.image.data, src, n);
      return Status::Ok();
    }
  }
  const size_t stride = bytes_per_line_ ? bytes_per_line_ : row_bytes;
  const size_t need = stride * static_cast<size_t>(height_px_ - 1) + row_bytes;
  if (stride < row_bytes || need > m.length)
    return Status(EIO, "camera " + path_ + ": buffer of " + std::to_string(m.length) +
                           " bytes is too small for " + std::to_string(width_px_) + "x" +
                           std::to_string(height_px_));
  out.image.create(height_px_, width_px_, type);
  for (int y = 0; y < height_px_; ++y)
    std::memcpy(out.image.ptr(y), src + stride * static_cast<size_t>(y), row_bytes);
  return Status::Ok();
}

}  // namespace omninav
