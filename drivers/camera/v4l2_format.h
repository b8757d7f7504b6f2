// V4L2 pixel formats and format negotiation — the pure part of opening a camera.
//
// A camera offers native formats (YUYV, MJPEG, ...) each at some frame sizes. The consumer asks
// for BGR24 (the FrameSource default), RGB24, or the raw bytes of a native format. NegotiateFormat
// picks the size and says whether libv4l2 has to convert; it never touches a device, so it is
// unit-tested with the format lists real cameras report.
//
// Thread-safety: plain values and pure functions; any thread.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/base/status.h"

namespace omninav {

constexpr uint32_t MakeFourCC(char a, char b, char c, char d) {
  return static_cast<uint32_t>(static_cast<uint8_t>(a)) |
         (static_cast<uint32_t>(static_cast<uint8_t>(b)) << 8) |
         (static_cast<uint32_t>(static_cast<uint8_t>(c)) << 16) |
         (static_cast<uint32_t>(static_cast<uint8_t>(d)) << 24);
}

// The fourccs this module names (same values as linux/videodev2.h).
inline constexpr uint32_t kFourCCYuyv = MakeFourCC('Y', 'U', 'Y', 'V');
inline constexpr uint32_t kFourCCUyvy = MakeFourCC('U', 'Y', 'V', 'Y');
inline constexpr uint32_t kFourCCMjpeg = MakeFourCC('M', 'J', 'P', 'G');
inline constexpr uint32_t kFourCCJpeg = MakeFourCC('J', 'P', 'E', 'G');
inline constexpr uint32_t kFourCCBgr24 = MakeFourCC('B', 'G', 'R', '3');
inline constexpr uint32_t kFourCCRgb24 = MakeFourCC('R', 'G', 'B', '3');
inline constexpr uint32_t kFourCCGrey = MakeFourCC('G', 'R', 'E', 'Y');
inline constexpr uint32_t kFourCCYuv420 = MakeFourCC('Y', 'U', '1', '2');
inline constexpr uint32_t kFourCCNv12 = MakeFourCC('N', 'V', '1', '2');

// "YUYV", "MJPG", ...; non-printable bytes as '?'.
std::string FourCCToString(uint32_t fourcc);
// Accepts a 4-character code ("YUYV", "MJPG", "BGR3") or a name: yuyv, mjpeg, bgr24, rgb24, grey.
Result<uint32_t> ParseFourCC(std::string_view text);
// Whether libv4l2 can convert this native format to BGR24/RGB24 (the formats it decodes).
bool Libv4l2CanConvert(uint32_t fourcc);

// What the consumer receives in Frame::image.
enum class PixelOutput {
  kBgr24,  // CV_8UC3 BGR; libv4l2 converts when the camera has no native BGR24
  kRgb24,  // CV_8UC3 RGB; likewise
  kRaw,    // the native bytes: YUYV/UYVY as CV_8UC2, GREY CV_8UC1, BGR/RGB CV_8UC3, compressed
           // (MJPEG) as one row of `bytesused` CV_8UC1
};
const char* PixelOutputName(PixelOutput output);

struct FrameSize {
  int width_px = 0;
  int height_px = 0;
  bool operator==(const FrameSize&) const = default;
};

// One VIDIOC_ENUM_FRAMESIZES answer: a discrete size (min == max) or a stepwise/continuous range.
struct FrameSizeRange {
  int min_width_px = 0, max_width_px = 0, step_width_px = 1;
  int min_height_px = 0, max_height_px = 0, step_height_px = 1;
  static FrameSizeRange Discrete(int w, int h) { return {w, w, 1, h, h, 1}; }
  // The size inside the range closest to `want` (clamped, snapped to the step).
  FrameSize Closest(FrameSize want) const;
};

struct DeviceFormat {
  uint32_t fourcc = 0;
  std::string description;
  bool compressed = false;
  bool emulated = false;              // listed by libv4l2's emulation, not by the driver
  std::vector<FrameSizeRange> sizes;  // empty: the driver does not enumerate sizes
};

struct FormatRequest {
  FrameSize size{640, 480};
  PixelOutput output = PixelOutput::kBgr24;
  // For kRaw: native formats acceptable, best first.
  std::vector<uint32_t> raw_preference{kFourCCYuyv, kFourCCMjpeg};
};

struct NegotiatedFormat {
  uint32_t fourcc = 0;         // what to VIDIOC_S_FMT (through libv4l2)
  uint32_t source_fourcc = 0;  // the native format whose sizes were used
  FrameSize size;              // the size to ask for (the driver may still adjust it)
  bool converted = false;      // libv4l2 converts source_fourcc -> fourcc
  bool exact_size = false;     // the device lists the requested size
};

// A dissimilarity of two sizes: 0 when equal; symmetric in up/down scaling.
double SizeDistance(FrameSize a, FrameSize b);

// Picks the format and size for `request` among the device's native (non-emulated) formats.
// BGR24/RGB24: a native match at the exact size wins (no conversion); otherwise the convertible
// native format with the closest size, ties going to the requested format, then YUYV (cheap to
// convert), then MJPEG, then the device's order. kRaw: the preferred formats in order, exact size
// first, then the closest size. EINVAL with the device's format list when nothing fits.
Result<NegotiatedFormat> NegotiateFormat(const std::vector<DeviceFormat>& formats,
                                         const FormatRequest& request);

// "YUYV 640x480 (webcam) ..." for logs and error messages.
std::string DescribeFormats(const std::vector<DeviceFormat>& formats);

}  // namespace omninav
