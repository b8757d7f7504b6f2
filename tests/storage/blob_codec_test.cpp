#include "storage/blob_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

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
  auto d = DecodeDescriptors(std::vector<uint8_t>(512 * 2 - 4), 2, 128, kDescriptorF32, "node 4");
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("node 4 descriptors: blob is 1020 bytes, expected 1024"),
            std::string::npos);
  EXPECT_FALSE(DecodeDescriptors(std::vector<uint8_t>(512), 1, 64, kDescriptorF32, "n").ok());
  // The uint8 form of 2 rows is 256 bytes; 512 bytes read as uint8 would be 4 rows.
  EXPECT_FALSE(DecodeDescriptors(std::vector<uint8_t>(512), 2, 128, kDescriptorU8, "n").ok());
  EXPECT_TRUE(DecodeDescriptors(std::vector<uint8_t>(512), 4, 128, kDescriptorU8, "n").ok());
  auto odd = DecodeDescriptors(std::vector<uint8_t>(256), 1, 128, 2, "node 5");
  ASSERT_FALSE(odd.ok());
  EXPECT_NE(odd.status().message().find("node 5: descriptor_value_bytes is 2"), std::string::npos);
  EXPECT_FALSE(DecodeDescriptors(std::vector<uint8_t>(512), -1, 128, kDescriptorF32, "n").ok());
  // rows * 512 wraps around to 512 in 64 bits (found by fuzz_map_blob): must be refused.
  EXPECT_FALSE(
      DecodeDescriptors(std::vector<uint8_t>(512), 4395513236313604097LL, 128, kDescriptorF32, "n")
          .ok());
  EXPECT_FALSE(DecodeU32(std::vector<uint8_t>(4), 4611686018427387905LL, "n").ok());
  // 2^62 + 1 floats wrap around to 4 bytes.
  EXPECT_FALSE(DecodeFloats(std::vector<uint8_t>(4), 4611686018427387905LL, "n").ok());
  EXPECT_FALSE(DecodeFloats(std::vector<uint8_t>(7), 2, "hist").ok());
  EXPECT_FALSE(DecodeU32(std::vector<uint8_t>(4), 2, "words").ok());
  // rows * 128 wraps around to 0 in 64 bits for the uint8 form.
  EXPECT_FALSE(DecodeDescriptors({}, 144115188075855872LL, 128, kDescriptorU8, "n").ok());
  EXPECT_TRUE(DecodeDescriptors({}, 0, 128, kDescriptorU8, "n").ok());
}

TEST(BlobCodec, IntegerDescriptorsAreStoredAsUint8AndComeBackExactly) {
  cv::Mat m(3, 128, CV_32F);
  cv::randu(m, 0, 256);
  for (int i = 0; i < 3 * 128; ++i) m.ptr<float>(0)[i] = std::floor(m.ptr<float>(0)[i]);
  m.at<float>(0, 0) = 0.f;
  m.at<float>(0, 1) = 255.f;
  const EncodedDescriptors e = EncodeDescriptors(m);
  EXPECT_EQ(e.value_bytes, kDescriptorU8);
  ASSERT_EQ(e.bytes.size(), 3u * 128u);
  EXPECT_EQ(e.bytes[1], 255);
  auto out = DecodeDescriptors(e.bytes, 3, 128, e.value_bytes, "n");
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->type(), CV_32F);
  EXPECT_EQ(cv::norm(*out, m, cv::NORM_INF), 0.0);
}

TEST(BlobCodec, AnyValueUint8CannotHoldExactlyKeepsTheWholeSetFloat32) {
  const float inexact[] = {0.5f, 256.f, -1.f, -0.f, std::nanf(""), 1e9f};
  for (float v : inexact) {
    cv::Mat m(2, 128, CV_32F, cv::Scalar(7));
    m.at<float>(1, 127) = v;
    const EncodedDescriptors e = EncodeDescriptors(m);
    EXPECT_EQ(e.value_bytes, kDescriptorF32) << v;
    auto out = DecodeDescriptors(e.bytes, 2, 128, e.value_bytes, "n");
    ASSERT_TRUE(out.ok());
    // Bit for bit (NaN != NaN and -0 == 0 as floats, so compare the bytes).
    EXPECT_EQ(std::memcmp(out->data, m.data, 2 * 128 * 4), 0) << v;
  }
  EXPECT_EQ(EncodeDescriptors(cv::Mat()).bytes.size(), 0u);
}

TEST(BlobCodec, PackFloat32AsU8) {
  const float ok[] = {0.f, 1.f, 254.f, 255.f};
  std::vector<uint8_t> f32(sizeof ok);
  std::memcpy(f32.data(), ok, sizeof ok);
  auto u8 = PackFloat32AsU8(f32);
  ASSERT_TRUE(u8.has_value());
  EXPECT_EQ(*u8, (std::vector<uint8_t>{0, 1, 254, 255}));
  const float bad[] = {3.f, 3.25f};
  std::vector<uint8_t> f32b(sizeof bad);
  std::memcpy(f32b.data(), bad, sizeof bad);
  EXPECT_FALSE(PackFloat32AsU8(f32b).has_value());
  EXPECT_FALSE(PackFloat32AsU8(std::vector<uint8_t>(7)).has_value());
  EXPECT_TRUE(PackFloat32AsU8({}).has_value());
}

}  // namespace
}  // namespace omninav::storage
