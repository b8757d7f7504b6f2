// Blob layouts for the node columns, with explicit sizes checked on both write and read.
//
//   keypoints:   feature_count x 32 bytes: x_px, y_px, bearing_rad, elevation_rad, scale,
//                response, angle_deg (7 x float32), octave (int32)
//   descriptors: descriptor_rows x descriptor_cols x float32, row-major (SIFT: cols = 128)
//   histogram:   histogram_bins x float32
//
// All little-endian (the store refuses to build on a big-endian host rather than write files
// another robot cannot read). A blob whose length does not match its stated size is an error that
// names the node and the column; it is never truncated or padded to fit.
//
// Thread-safety: pure functions.
#pragma once

#include <cstdint>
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
std::span<const uint8_t> DescriptorBytes(const cv::Mat& descriptors);
Result<cv::Mat> DecodeDescriptors(std::span<const uint8_t> blob, int64_t rows, int64_t cols,
                                  const std::string& what);

std::vector<uint8_t> EncodeFloats(const std::vector<float>& v);
Result<std::vector<float>> DecodeFloats(std::span<const uint8_t> blob, int64_t count,
                                        const std::string& what);

// uint32 arrays (visual-word ids of a node).
std::vector<uint8_t> EncodeU32(const std::vector<uint32_t>& v);
Result<std::vector<uint32_t>> DecodeU32(std::span<const uint8_t> blob, int64_t count,
                                        const std::string& what);

}  // namespace omninav::storage
