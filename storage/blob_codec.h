// Blob layouts for the node columns, with explicit sizes checked on both write and read.
//
//   keypoints:   feature_count x 32 bytes: x_px, y_px, bearing_rad, elevation_rad, scale,
//                response, angle_deg (7 x float32), octave (int32)
//   descriptors: descriptor_rows x descriptor_cols values, row-major (SIFT: cols = 128), each
//                descriptor_value_bytes wide: 1 = uint8 (schema v3; OpenCV's SIFT descriptors are
//                integers 0..255 held in floats, so nothing is lost and a node is ~4x smaller),
//                4 = float32 (anything else, e.g. RootSIFT's square roots, kept exactly)
//   histogram:   histogram_bins x float32
//
// All little-endian (the store refuses to build on a big-endian host rather than write files
// another robot cannot read). A blob whose length does not match its stated size is an error that
// names the node and the column; it is never truncated or padded to fit.
//
// Thread-safety: pure functions.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "drivers/base/status.h"
#include "nav/vision/feature_set.h"

namespace omninav::storage {

inline constexpr int kKeypointStrideBytes = 32;
inline constexpr int kDescriptorCols = 128;

std::vector<uint8_t> EncodeKeypoints(const std::vector<Feature>& features);
Result<std::vector<Feature>> DecodeKeypoints(std::span<const uint8_t> blob, int64_t count,
                                             int64_t stride_bytes, const std::string& what);

// The FeatureSet's descriptors must be features.size() x 128 CV_32F (or empty with no features).
Status CheckFeatureSet(const FeatureSet& fs, const std::string& what);

// descriptor_value_bytes: how each descriptor value is stored.
inline constexpr int kDescriptorU8 = 1;
inline constexpr int kDescriptorF32 = 4;
// The stored form of CV_32F descriptors: uint8 when every value is an integer 0..255 (exactly
// representable), float32 otherwise. Decoding gives back the same CV_32F values bit for bit.
struct EncodedDescriptors {
  int value_bytes = kDescriptorU8;
  std::vector<uint8_t> bytes;
};
EncodedDescriptors EncodeDescriptors(const cv::Mat& descriptors);
// `blob` as packed by EncodeDescriptors, or as raw float32 of `rows` x 128; always CV_32F out.
Result<cv::Mat> DecodeDescriptors(std::span<const uint8_t> blob, int64_t rows, int64_t cols,
                                  int64_t value_bytes, const std::string& what);
// Little-endian float32 values -> uint8, or nullopt when one of them is not an integer 0..255
// (or the size is not a whole number of floats). The v2 -> v3 migration uses it.
std::optional<std::vector<uint8_t>> PackFloat32AsU8(std::span<const uint8_t> f32);

std::vector<uint8_t> EncodeFloats(const std::vector<float>& v);
Result<std::vector<float>> DecodeFloats(std::span<const uint8_t> blob, int64_t count,
                                        const std::string& what);

// uint32 arrays (visual-word ids of a node).
std::vector<uint8_t> EncodeU32(const std::vector<uint32_t>& v);
Result<std::vector<uint32_t>> DecodeU32(std::span<const uint8_t> blob, int64_t count,
                                        const std::string& what);

}  // namespace omninav::storage
