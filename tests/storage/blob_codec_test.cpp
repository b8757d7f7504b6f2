#include "storage/blob_codec.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

namespace omninav::storage {
namespace {

TEST(BlobCodec, KeypointsRoundTrip) {
  std::vector<Feature> in = {{1, 2, 0.5f, 0.1f, 3, 0.01f, 90, 2}, {4, 5, -3, 0, 1, 0, 0, -1}};
  auto blob = EncodeKeypoints(in);
  ASSERT_EQ(blob.size(), 64u);
  auto out = DecodeKeypoints(blob, 2, kKeypointStrideBytes, "node 1");
  ASSERT_TRUE(out.ok());
  EXPECT_EQ((*out)[1].octave, -1);
  EXPECT_EQ((*out)[0].bearing_rad, 0.5f);
}

TEST(BlobCodec, WrongSizesAreErrorsNamingTheNode) {
  std::vector<uint8_t> blob(100);
  auto kp = DecodeKeypoints(blob, 3, kKeypointStrideBytes, "node 9");
  ASSERT_FALSE(kp.ok());
  EXPECT_EQ(kp.status().message(),
            "node 9 keypoints: blob is 100 bytes, expected 96 (3 features x 32 bytes)");
  EXPECT_FALSE(DecodeKeypoints(blob, 3, 28, "node 9").ok());
  // 2^59 + 2 keypoints of 32 bytes wrap around to 64 bytes in 64 bits.
  EXPECT_FALSE(DecodeKeypoints(std::vector<uint8_t>(64), 576460752303423490LL, kKeypointStrideBytes,
                               "node 9")
                   .ok());
  auto d = DecodeDescriptors(std::vector<uint8_t>(512 * 2 - 4), 2, 128, "node 4");
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("node 4 descriptors: blob is 1020 bytes, expected 1024"),
            std::string::npos);
  EXPECT_FALSE(DecodeDescriptors(std::vector<uint8_t>(512), 1, 64, "n").ok());
  EXPECT_FALSE(DecodeDescriptors(std::vector<uint8_t>(512), -1, 128, "n").ok());
  // rows * 512 wraps around to 512 in 64 bits (found by fuzz_map_blob): must be refused.
  EXPECT_FALSE(DecodeDescriptors(std::vector<uint8_t>(512), 4395513236313604097LL, 128, "n").ok());
  EXPECT_FALSE(DecodeU32(std::vector<uint8_t>(4), 4611686018427387905LL, "n").ok());
  // 2^62 + 1 floats wrap around to 4 bytes.
  EXPECT_FALSE(DecodeFloats(std::vector<uint8_t>(4), 4611686018427387905LL, "n").ok());
  EXPECT_FALSE(DecodeFloats(std::vector<uint8_t>(7), 2, "hist").ok());
  EXPECT_FALSE(DecodeU32(std::vector<uint8_t>(4), 2, "words").ok());
  EXPECT_TRUE(DecodeDescriptors({}, 0, 128, "n").ok());
}

TEST(BlobCodec, DescriptorsRoundTrip) {
  cv::Mat m(3, 128, CV_32F);
  cv::randu(m, 0, 255);
  auto out = DecodeDescriptors(DescriptorBytes(m), 3, 128, "n");
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(cv::norm(*out, m, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace omninav::storage
