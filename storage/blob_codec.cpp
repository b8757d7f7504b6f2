#include "storage/blob_codec.h"

#include <bit>
#include <cstring>
#include <limits>

namespace omninav::storage {

static_assert(std::endian::native == std::endian::little,
              "map blobs are little-endian; add byte swapping before building for this host");
static_assert(sizeof(float) == 4);

namespace {
Status SizeError(const std::string& what, size_t got, int64_t want_bytes, const std::string& why) {
  return Status(EILSEQ, what + ": blob is " + std::to_string(got) + " bytes, expected " +
                            std::to_string(want_bytes) + " (" + why + ")");
}
// True when `blob_size` holds exactly `rows` records of `row_bytes`. Compared by division, since
// rows * row_bytes wraps around for a hostile row count (found by fuzz_map_blob).
bool HoldsExactly(size_t blob_size, int64_t rows, size_t row_bytes) {
  return rows >= 0 && rows <= std::numeric_limits<int>::max() && blob_size % row_bytes == 0 &&
         static_cast<uint64_t>(rows) == blob_size / row_bytes;
}
// The byte count the caller asked for, or -1 where it does not fit in 64 bits (for messages).
int64_t WantedBytes(int64_t rows, size_t row_bytes) {
  const auto rb = static_cast<int64_t>(row_bytes);
  return rows >= 0 && rows <= std::numeric_limits<int64_t>::max() / rb ? rows * rb : -1;
}
}  // namespace

std::vector<uint8_t> EncodeKeypoints(const std::vector<Feature>& features) {
  std::vector<uint8_t> out(features.size() * kKeypointStrideBytes);
  uint8_t* p = out.data();
  for (const Feature& f : features) {
    const float v[7] = {f.x_px,  f.y_px,     f.bearing_rad, f.elevation_rad,
                        f.scale, f.response, f.angle_deg};
    const int32_t octave = f.octave;
    std::memcpy(p, v, sizeof v);
    std::memcpy(p + sizeof v, &octave, sizeof octave);
    p += kKeypointStrideBytes;
  }
  return out;
}

Result<std::vector<Feature>> DecodeKeypoints(std::span<const uint8_t> blob, int64_t count,
                                             int64_t stride_bytes, const std::string& what) {
  if (stride_bytes != kKeypointStrideBytes)
    return Status(EILSEQ, what + ": keypoint stride " + std::to_string(stride_bytes) +
                              " bytes is not the supported " +
                              std::to_string(kKeypointStrideBytes));
  if (!HoldsExactly(blob.size(), count, kKeypointStrideBytes))
    return SizeError(what + " keypoints", blob.size(), WantedBytes(count, kKeypointStrideBytes),
                     std::to_string(count) + " features x 32 bytes");
  std::vector<Feature> out(static_cast<size_t>(count));
  const uint8_t* p = blob.data();
  for (Feature& f : out) {
    float v[7];
    int32_t octave;
    std::memcpy(v, p, sizeof v);
    std::memcpy(&octave, p + sizeof v, sizeof octave);
    f = Feature{v[0], v[1], v[2], v[3], v[4], v[5], v[6], octave};
    p += kKeypointStrideBytes;
  }
  return out;
}

Status CheckFeatureSet(const FeatureSet& fs, const std::string& what) {
  const cv::Mat& d = fs.descriptors;
  if (fs.features.empty() && d.empty()) return Status::Ok();
  if (d.type() != CV_32F || d.cols != kDescriptorCols)
    return Status::Invalid(what + ": descriptors must be N x 128 CV_32F (got " +
                           std::to_string(d.rows) + " x " + std::to_string(d.cols) + ", type " +
                           std::to_string(d.type()) + ")");
  if (static_cast<size_t>(d.rows) != fs.features.size())
    return Status::Invalid(what + ": " + std::to_string(fs.features.size()) + " features but " +
                           std::to_string(d.rows) + " descriptor rows");
  return Status::Ok();
}

namespace {
// The uint8 a float32 descriptor value is stored as, or -1 if uint8 cannot hold it exactly (a
// fraction, out of range, NaN, or -0.0f, whose sign bit would not come back).
int ExactU8(float v) {
  if (!(v >= 0.f && v <= 255.f)) return -1;
  const auto b = static_cast<uint8_t>(v);
  return std::bit_cast<uint32_t>(static_cast<float>(b)) == std::bit_cast<uint32_t>(v) ? b : -1;
}
}  // namespace

EncodedDescriptors EncodeDescriptors(const cv::Mat& descriptors) {
  EncodedDescriptors out;
  if (descriptors.empty()) return out;
  // Callers pass continuous CV_32F matrices (CheckFeatureSet + clone if needed in the store).
  const auto* v = descriptors.ptr<float>(0);
  const size_t n = descriptors.total();
  out.bytes.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const int b = ExactU8(v[i]);
    if (b < 0) {
      out.value_bytes = kDescriptorF32;
      out.bytes.resize(n * 4);
      std::memcpy(out.bytes.data(), v, n * 4);
      return out;
    }
    out.bytes[i] = static_cast<uint8_t>(b);
  }
  return out;
}

Result<cv::Mat> DecodeDescriptors(std::span<const uint8_t> blob, int64_t rows, int64_t cols,
                                  int64_t value_bytes, const std::string& what) {
  if (cols != kDescriptorCols)
    return Status(EILSEQ, what + ": descriptor_cols is " + std::to_string(cols) + ", expected 128");
  if (value_bytes != kDescriptorU8 && value_bytes != kDescriptorF32)
    return Status(EILSEQ, what + ": descriptor_value_bytes is " + std::to_string(value_bytes) +
                              ", expected 1 (uint8) or 4 (float32)");
  const size_t row_bytes = kDescriptorCols * static_cast<size_t>(value_bytes);
  if (!HoldsExactly(blob.size(), rows, row_bytes))
    return SizeError(
        what + " descriptors", blob.size(), WantedBytes(rows, row_bytes),
        std::to_string(rows) + " rows x 128 x " + std::to_string(value_bytes) + " bytes");
  cv::Mat m(static_cast<int>(rows), static_cast<int>(cols), CV_32F);
  if (blob.empty()) return m;
  if (value_bytes == kDescriptorF32) {
    std::memcpy(m.data, blob.data(), blob.size());
  } else {
    // convertTo only reads through the header; the const_cast never leads to a write.
    cv::Mat(m.rows, m.cols, CV_8U, const_cast<uint8_t*>(blob.data())).convertTo(m, CV_32F);
  }
  return m;
}

std::optional<std::vector<uint8_t>> PackFloat32AsU8(std::span<const uint8_t> f32) {
  if (f32.size() % 4 != 0) return std::nullopt;
  std::vector<uint8_t> out(f32.size() / 4);
  for (size_t i = 0; i < out.size(); ++i) {
    float v;
    std::memcpy(&v, f32.data() + 4 * i, 4);
    const int b = ExactU8(v);
    if (b < 0) return std::nullopt;
    out[i] = static_cast<uint8_t>(b);
  }
  return out;
}

std::vector<uint8_t> EncodeFloats(const std::vector<float>& v) {
  std::vector<uint8_t> out(v.size() * 4);
  if (!v.empty()) std::memcpy(out.data(), v.data(), out.size());
  return out;
}

Result<std::vector<float>> DecodeFloats(std::span<const uint8_t> blob, int64_t count,
                                        const std::string& what) {
  if (!HoldsExactly(blob.size(), count, 4))
    return SizeError(what, blob.size(), WantedBytes(count, 4),
                     std::to_string(count) + " x float32");
  std::vector<float> out(static_cast<size_t>(count));
  if (!blob.empty()) std::memcpy(out.data(), blob.data(), blob.size());
  return out;
}

std::vector<uint8_t> EncodeU32(const std::vector<uint32_t>& v) {
  std::vector<uint8_t> out(v.size() * 4);
  if (!v.empty()) std::memcpy(out.data(), v.data(), out.size());
  return out;
}

Result<std::vector<uint32_t>> DecodeU32(std::span<const uint8_t> blob, int64_t count,
                                        const std::string& what) {
  if (!HoldsExactly(blob.size(), count, 4))
    return SizeError(what, blob.size(), WantedBytes(count, 4), std::to_string(count) + " x uint32");
  std::vector<uint32_t> out(static_cast<size_t>(count));
  if (!blob.empty()) std::memcpy(out.data(), blob.data(), blob.size());
  return out;
}

}  // namespace omninav::storage
