// V4l2Camera: a FrameSource on a real V4L2 capture device, through libv4l2.
//
// Open: the selector (device_locator.h) is resolved to a node, opened O_RDWR|O_NONBLOCK|O_CLOEXEC,
// checked with VIDIOC_QUERYCAP, its native formats enumerated (VIDIOC_ENUM_FMT /
// VIDIOC_ENUM_FRAMESIZES) and negotiated (v4l2_format.h), then handed to libv4l2
// (v4l2_fd_open), which converts YUYV, MJPEG, ... to BGR24/RGB24 when asked (kRaw disables that).
// Streaming: a ring of `buffer_count` mmap buffers, poll() with the caller's timeout, DQBUF,
// copy into Frame::image, QBUF back. The kernel keeps filling the other buffers meanwhile, so a
// consumer slower than the camera sees sequence gaps (counted as dropped), never a backlog.
//
// Timestamps are the driver's, on CLOCK_MONOTONIC, when the buffer says so
// (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC). Drivers that do not flag their clock (v4l2loopback stamps
// with ktime_get_ts64 but sets no flag) get their stamp used when it is plausible on
// CLOCK_MONOTONIC (not in the future, not older than `max_stamp_age`), else the dequeue time;
// stats() counts which.
//
// Reconnect: when the device goes away (ENODEV/ENXIO/EIO on poll or DQBUF, see IsDeviceLost) or
// stalls (no frame for `stall_timeout` while streaming), next() closes everything and returns
// ENODEV once; the following next() calls reopen it (every `reopen_interval` within their
// timeout) and go on streaming with the same format. Sequence numbers restart then; the gap is not
// counted as dropped frames.
//
// Thread-safety: one capture thread calls start(), next(), stop() and the accessors. To share
// statistics with other threads, copy stats() into a Latest<CaptureStats>.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "drivers/base/time.h"
#include "drivers/camera/device_locator.h"
#include "drivers/camera/frame_source.h"
#include "drivers/camera/v4l2_format.h"

namespace omninav {

struct V4l2CameraOptions {
  std::string device = "/dev/video0";  // a DeviceSelector (path, by-id:, by-path:, card:, bus:)
  int width_px = 640;
  int height_px = 480;
  PixelOutput output = PixelOutput::kBgr24;
  std::vector<uint32_t> raw_preference{kFourCCYuyv, kFourCCMjpeg};  // for kRaw
  double frame_rate_hz = 0;                          // 0: the driver's default; else VIDIOC_S_PARM
  int buffer_count = 4;                              // the driver may grant fewer (v4l2loopback: 2)
  bool reconnect = true;                             // false: ENODEV is final until start() again
  Duration stall_timeout = std::chrono::seconds(2);  // 0: never treat silence as loss
  Duration reopen_interval = std::chrono::milliseconds(100);
  // For drivers with unflagged stamps: a CLOCK_REALTIME or garbage stamp is far from
  // CLOCK_MONOTONIC's now; a frame that sat in the ring for a while is not.
  Duration max_stamp_age = std::chrono::seconds(60);
};

struct CaptureStats {
  uint64_t frames = 0;           // delivered by next()
  uint64_t dropped = 0;          // sequence gaps (frames the driver made and we never saw)
  uint64_t corrupted = 0;        // buffers flagged V4L2_BUF_FLAG_ERROR (skipped)
  uint64_t timeouts = 0;         // next() calls that returned ETIMEDOUT
  uint64_t disconnects = 0;      // times the device was lost (gone or stalled)
  uint64_t reconnects = 0;       // successful reopen after a loss
  uint64_t reopen_failures = 0;  // reopen attempts that failed
  uint64_t driver_stamps = 0;    // frames stamped by the driver's monotonic clock
  uint64_t dequeue_stamps = 0;   // frames stamped at dequeue (driver stamp absent/implausible)
};

class V4l2Camera final : public FrameSource {
 public:
  explicit V4l2Camera(V4l2CameraOptions options);
  ~V4l2Camera() override;
  V4l2Camera(const V4l2Camera&) = delete;
  V4l2Camera& operator=(const V4l2Camera&) = delete;

  // Opens, negotiates and starts streaming. Errors name the device and what to check
  // (camera_error.h); EINVAL for a bad selector or a format the device cannot give.
  Status start() override;
  void stop() override;
  // OK with a frame; ETIMEDOUT; ENODEV when the device is (still) gone — call again to reconnect;
  // EINVAL/ENOTTY etc. when reopening found a different, unusable device.
  Status next(Frame& out, Duration timeout) override;

  bool streaming() const { return fd_ >= 0; }
  const CaptureStats& stats() const { return stats_; }
  const std::string& device_path() const { return path_; }
  const VideoDeviceInfo& device_info() const { return info_; }
  const std::vector<DeviceFormat>& device_formats() const { return formats_; }
  const NegotiatedFormat& format() const { return negotiated_; }
  // What the driver granted after S_FMT (may differ from the request).
  int width_px() const { return width_px_; }
  int height_px() const { return height_px_; }
  uint32_t bytes_per_line() const { return bytes_per_line_; }
  int buffer_count() const { return static_cast<int>(buffers_.size()); }
  const V4l2CameraOptions& options() const { return options_; }

 private:
  struct Mapping {
    void* addr = nullptr;
    size_t length = 0;
  };

  Status Open();                           // resolve, open, negotiate, map, stream
  void Close();                            // stream off, unmap, close
  Status Lost(int err, const char* what);  // close, count, ENODEV status
  Status Reopen(Timestamp deadline);
  Status Dequeue(Frame& out, bool& got);
  Status CopyOut(const Mapping& m, uint32_t bytesused, Frame& out) const;

  V4l2CameraOptions options_;
  bool started_ = false;
  int fd_ = -1;  // a libv4l2 fd (v4l2_close); -1 when not streaming
  std::string path_;
  VideoDeviceInfo info_;
  std::vector<DeviceFormat> formats_;
  NegotiatedFormat negotiated_;
  int width_px_ = 0, height_px_ = 0;
  uint32_t bytes_per_line_ = 0, size_image_ = 0, pixel_format_ = 0;
  std::vector<Mapping> buffers_;
  bool have_sequence_ = false;
  uint32_t last_sequence_ = 0;
  Timestamp last_frame_at_{0};  // CLOCK_MONOTONIC of the last frame (or of streaming start)
  Timestamp next_reopen_at_{0};
  CaptureStats stats_;
};

}  // namespace omninav
