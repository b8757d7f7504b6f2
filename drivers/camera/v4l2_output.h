// V4l2Output: writes frames into a V4L2 OUTPUT device — v4l2loopback, so that rendered images
// (the simulator) come out of a real /dev/videoN for another process to capture (HIL).
//
// open(): QUERYCAP must show V4L2_CAP_VIDEO_OUTPUT; VIDIOC_S_FMT on the OUTPUT queue with the
// pixel format and size; every write() then hands one whole frame to the driver with write(2)
// (v4l2loopback copies it into its ring and wakes the readers). The fd is O_CLOEXEC and closed
// by close() or the destructor; closing is how a test "pulls the camera away".
//
// Thread-safety: one thread (the simulator's camera thread) calls everything.
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core/mat.hpp>

#include "drivers/base/status.h"
#include "drivers/base/unique_fd.h"
#include "drivers/camera/v4l2_format.h"

namespace omninav {

struct V4l2OutputOptions {
  std::string device = "/dev/video9";  // a DeviceSelector; card:/bus: match OUTPUT nodes
  int width_px = 640;
  int height_px = 480;
  uint32_t fourcc = kFourCCBgr24;  // BGR24, RGB24, YUYV, GREY: raw frames; MJPEG: JPEG bytes
};

class V4l2Output {
 public:
  explicit V4l2Output(V4l2OutputOptions options) : options_(std::move(options)) {}

  Status open();
  void close() { fd_.reset(); }
  bool is_open() const { return fd_.valid(); }

  // A whole frame: CV_8UC3 for BGR24/RGB24, CV_8UC2 for YUYV, CV_8UC1 for GREY, at the open
  // size (EINVAL otherwise); for MJPEG a 1-row CV_8UC1 of JPEG bytes.
  Status write(const cv::Mat& image);
  Status write_bytes(const void* data, size_t size);

  const std::string& device_path() const { return path_; }
  // sizeimage of the negotiated format: the bytes of one raw frame.
  size_t frame_bytes() const { return frame_bytes_; }
  uint64_t frames_written() const { return frames_written_; }

 private:
  V4l2OutputOptions options_;
  UniqueFd fd_;
  std::string path_;
  size_t frame_bytes_ = 0;
  uint32_t bytes_per_line_ = 0;
  uint64_t frames_written_ = 0;
};

}  // namespace omninav
