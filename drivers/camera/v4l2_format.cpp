#include "drivers/camera/v4l2_format.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <optional>

namespace omninav {
namespace {

// The native formats libv4lconvert decodes to RGB24/BGR24 (v4lconvert's supported source list,
// restricted to the ones cameras commonly offer).
constexpr uint32_t kConvertible[] = {
    kFourCCYuyv,
    kFourCCUyvy,
    MakeFourCC('Y', 'V', 'Y', 'U'),
    kFourCCMjpeg,
    kFourCCJpeg,
    kFourCCBgr24,
    kFourCCRgb24,
    kFourCCGrey,
    kFourCCYuv420,
    MakeFourCC('Y', 'V', '1', '2'),
    kFourCCNv12,
    MakeFourCC('N', 'V', '2', '1'),
    MakeFourCC('N', 'V', '1', '6'),
    MakeFourCC('R', 'G', 'B', 'P'),  // RGB565
    MakeFourCC('B', 'A', '8', '1'),  // Bayer BGGR8
    MakeFourCC('G', 'B', 'R', 'G'),
    MakeFourCC('G', 'R', 'B', 'G'),
    MakeFourCC('R', 'G', 'G', 'B'),
};

struct Candidate {
  const DeviceFormat* format = nullptr;
  FrameSize size;
  double distance = std::numeric_limits<double>::infinity();
  int rank = 0;  // lower is preferred on equal distance
};

// The closest size the format offers; the requested size itself when it lists none.
Candidate BestSize(const DeviceFormat& f, FrameSize want, int rank) {
  Candidate c{&f, want, 0.0, rank};
  if (f.sizes.empty()) return c;
  c.distance = std::numeric_limits<double>::infinity();
  for (const FrameSizeRange& r : f.sizes) {
    const FrameSize s = r.Closest(want);
    const double d = SizeDistance(s, want);
    // On equal distance prefer the larger size: downscaling keeps detail.
    if (d < c.distance ||
        (d == c.distance && s.width_px * s.height_px > c.size.width_px * c.size.height_px)) {
      c.distance = d;
      c.size = s;
    }
  }
  return c;
}

bool Better(const Candidate& a, const Candidate& b) {
  if (a.distance != b.distance) return a.distance < b.distance;
  return a.rank < b.rank;
}

int Snap(int want, int lo, int hi, int step) {
  if (hi < lo) std::swap(lo, hi);
  want = std::clamp(want, lo, hi);
  if (step <= 1) return want;
  const int k = static_cast<int>(std::lround(static_cast<double>(want - lo) / step));
  return std::min(hi, lo + k * step);
}

}  // namespace

std::string FourCCToString(uint32_t fourcc) {
  std::string s(4, '?');
  for (int i = 0; i < 4; ++i) {
    const auto c = static_cast<unsigned char>((fourcc >> (8 * i)) & 0xff);
    if (std::isprint(c)) s[static_cast<size_t>(i)] = static_cast<char>(c);
  }
  return s;
}

Result<uint32_t> ParseFourCC(std::string_view text) {
  std::string lower(text);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower == "yuyv" || lower == "yuy2") return kFourCCYuyv;
  if (lower == "uyvy") return kFourCCUyvy;
  if (lower == "mjpeg" || lower == "mjpg") return kFourCCMjpeg;
  if (lower == "jpeg") return kFourCCJpeg;
  if (lower == "bgr24" || lower == "bgr3") return kFourCCBgr24;
  if (lower == "rgb24" || lower == "rgb3") return kFourCCRgb24;
  if (lower == "grey" || lower == "gray" || lower == "gray8") return kFourCCGrey;
  if (text.size() == 4) return MakeFourCC(text[0], text[1], text[2], text[3]);
  return Status::Invalid("camera: unknown pixel format '" + std::string(text) +
                         "' (want a fourcc like YUYV/MJPG or yuyv, mjpeg, bgr24, rgb24, grey)");
}

bool Libv4l2CanConvert(uint32_t fourcc) {
  return std::find(std::begin(kConvertible), std::end(kConvertible), fourcc) !=
         std::end(kConvertible);
}

const char* PixelOutputName(PixelOutput output) {
  switch (output) {
    case PixelOutput::kBgr24:
      return "bgr24";
    case PixelOutput::kRgb24:
      return "rgb24";
    case PixelOutput::kRaw:
      return "raw";
  }
  return "?";
}

FrameSize FrameSizeRange::Closest(FrameSize want) const {
  return {Snap(want.width_px, min_width_px, max_width_px, step_width_px),
          Snap(want.height_px, min_height_px, max_height_px, step_height_px)};
}

double SizeDistance(FrameSize a, FrameSize b) {
  if (a == b) return 0.0;
  if (a.width_px <= 0 || a.height_px <= 0 || b.width_px <= 0 || b.height_px <= 0)
    return std::numeric_limits<double>::infinity();
  // Log ratios: 320 vs 640 is as far as 1280 vs 640.
  return std::abs(std::log(static_cast<double>(a.width_px) / b.width_px)) +
         std::abs(std::log(static_cast<double>(a.height_px) / b.height_px));
}

Result<NegotiatedFormat> NegotiateFormat(const std::vector<DeviceFormat>& formats,
                                         const FormatRequest& request) {
  if (request.size.width_px <= 0 || request.size.height_px <= 0)
    return Status::Invalid("camera: requested frame size must be positive, got " +
                           std::to_string(request.size.width_px) + "x" +
                           std::to_string(request.size.height_px));
  std::vector<const DeviceFormat*> native;
  for (const DeviceFormat& f : formats)
    if (!f.emulated) native.push_back(&f);
  if (native.empty()) return Status::Invalid("camera: the device lists no native pixel format");

  std::optional<Candidate> best;
  NegotiatedFormat out;
  if (request.output == PixelOutput::kRaw) {
    if (request.raw_preference.empty())
      return Status::Invalid("camera: raw output needs at least one preferred pixel format");
    for (size_t i = 0; i < request.raw_preference.size(); ++i)
      for (const DeviceFormat* f : native)
        if (f->fourcc == request.raw_preference[i]) {
          const Candidate c = BestSize(*f, request.size, static_cast<int>(i));
          if (!best || Better(c, *best)) best = c;
        }
    if (!best) {
      std::string want;
      for (uint32_t p : request.raw_preference)
        want += (want.empty() ? "" : ", ") + FourCCToString(p);
      return Status::Invalid("camera: the device offers none of " + want + " (it has " +
                             DescribeFormats(formats) + ")");
    }
    out.fourcc = best->format->fourcc;
    out.converted = false;
  } else {
    const uint32_t target = request.output == PixelOutput::kBgr24 ? kFourCCBgr24 : kFourCCRgb24;
    int order = 0;
    for (const DeviceFormat* f : native) {
      ++order;
      if (!Libv4l2CanConvert(f->fourcc)) continue;
      // Rank: the target itself, then cheap YUYV, then MJPEG (decode cost), then device order.
      int rank = 100 + order;
      if (f->fourcc == target)
        rank = 0;
      else if (f->fourcc == kFourCCYuyv)
        rank = 1;
      else if (f->fourcc == kFourCCMjpeg)
        rank = 2;
      const Candidate c = BestSize(*f, request.size, rank);
      if (!best || Better(c, *best)) best = c;
    }
    if (!best)
      return Status::Invalid(std::string("camera: libv4l2 cannot convert any of the device's "
                                         "formats to ") +
                             PixelOutputName(request.output) + " (it has " +
                             DescribeFormats(formats) + ")");
    out.fourcc = target;
    out.converted = best->format->fourcc != target;
  }
  out.source_fourcc = best->format->fourcc;
  out.size = best->size;
  out.exact_size = best->distance == 0.0;
  return out;
}

std::string DescribeFormats(const std::vector<DeviceFormat>& formats) {
  if (formats.empty()) return "no formats";
  std::string s;
  for (const DeviceFormat& f : formats) {
    if (!s.empty()) s += "; ";
    s += FourCCToString(f.fourcc);
    if (f.emulated) s += "(emulated)";
    int shown = 0;
    for (const FrameSizeRange& r : f.sizes) {
      if (shown++ == 6) {
        s += " ...";
        break;
      }
      s += " " + std::to_string(r.min_width_px) + "x" + std::to_string(r.min_height_px);
      if (r.max_width_px != r.min_width_px || r.max_height_px != r.min_height_px)
        s += "-" + std::to_string(r.max_width_px) + "x" + std::to_string(r.max_height_px);
    }
  }
  return s;
}

}  // namespace omninav
