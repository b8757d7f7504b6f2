#include "drivers/camera/v4l2_format.h"

#include <gtest/gtest.h>

namespace omninav {
namespace {

// What a typical UVC webcam reports: YUYV at small sizes only, MJPEG up to 1080p.
std::vector<DeviceFormat> Webcam() {
  DeviceFormat yuyv{kFourCCYuyv,
                    "YUYV 4:2:2",
                    false,
                    false,
                    {FrameSizeRange::Discrete(640, 480), FrameSizeRange::Discrete(320, 240),
                     FrameSizeRange::Discrete(160, 120)}};
  DeviceFormat mjpg{kFourCCMjpeg,
                    "Motion-JPEG",
                    true,
                    false,
                    {FrameSizeRange::Discrete(1920, 1080), FrameSizeRange::Discrete(1280, 720),
                     FrameSizeRange::Discrete(640, 480)}};
  return {yuyv, mjpg};
}

TEST(FourCC, RoundTripsAndParsesNames) {
  EXPECT_EQ(FourCCToString(kFourCCYuyv), "YUYV");
  EXPECT_EQ(FourCCToString(kFourCCMjpeg), "MJPG");
  EXPECT_EQ(FourCCToString(0x01020304), "????");
  EXPECT_EQ(ParseFourCC("yuyv").value(), kFourCCYuyv);
  EXPECT_EQ(ParseFourCC("MJPEG").value(), kFourCCMjpeg);
  EXPECT_EQ(ParseFourCC("bgr24").value(), kFourCCBgr24);
  EXPECT_EQ(ParseFourCC("NV12").value(), kFourCCNv12);
  const auto bad = ParseFourCC("h264-ish");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), EINVAL);
  EXPECT_NE(bad.status().message().find("h264-ish"), std::string::npos);
}

TEST(FrameSizeRange, ClosestClampsAndSnapsToTheStep) {
  const FrameSizeRange r{16, 1920, 16, 16, 1080, 8};
  EXPECT_EQ(r.Closest({640, 480}), (FrameSize{640, 480}));
  EXPECT_EQ(r.Closest({645, 483}), (FrameSize{640, 480}));
  EXPECT_EQ(r.Closest({4000, 4000}), (FrameSize{1920, 1080}));
  EXPECT_EQ(r.Closest({1, 1}), (FrameSize{16, 16}));
  EXPECT_EQ(FrameSizeRange::Discrete(320, 240).Closest({640, 480}), (FrameSize{320, 240}));
}

TEST(NegotiateFormat, BgrFromYuyvAtTheExactSize) {
  const auto n = NegotiateFormat(Webcam(), {{640, 480}, PixelOutput::kBgr24, {}});
  ASSERT_TRUE(n.ok()) << n.status().ToString();
  EXPECT_EQ(n->fourcc, kFourCCBgr24);
  EXPECT_EQ(n->source_fourcc, kFourCCYuyv);  // cheaper than decoding MJPEG at the same size
  EXPECT_TRUE(n->converted);
  EXPECT_TRUE(n->exact_size);
  EXPECT_EQ(n->size, (FrameSize{640, 480}));
}

TEST(NegotiateFormat, LargeSizesComeFromMjpeg) {
  const auto n = NegotiateFormat(Webcam(), {{1280, 720}, PixelOutput::kRgb24, {}});
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(n->fourcc, kFourCCRgb24);
  EXPECT_EQ(n->source_fourcc, kFourCCMjpeg);
  EXPECT_EQ(n->size, (FrameSize{1280, 720}));
}

TEST(NegotiateFormat, NativeBgrNeedsNoConversion) {
  auto formats = Webcam();
  formats.push_back({kFourCCBgr24, "BGR24", false, false, {FrameSizeRange::Discrete(640, 480)}});
  const auto n = NegotiateFormat(formats, {{640, 480}, PixelOutput::kBgr24, {}});
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(n->source_fourcc, kFourCCBgr24);
  EXPECT_FALSE(n->converted);
}

TEST(NegotiateFormat, ClosestSizeWhenTheExactOneIsMissing) {
  const auto n = NegotiateFormat(Webcam(), {{800, 600}, PixelOutput::kBgr24, {}});
  ASSERT_TRUE(n.ok());
  EXPECT_FALSE(n->exact_size);
  EXPECT_EQ(n->size, (FrameSize{640, 480}));
}

TEST(NegotiateFormat, EmulatedFormatsAreNotSources) {
  std::vector<DeviceFormat> f = {
      {kFourCCBgr24, "BGR24 (emulated)", false, true, {FrameSizeRange::Discrete(640, 480)}},
      {kFourCCYuyv, "YUYV", false, false, {FrameSizeRange::Discrete(640, 480)}}};
  const auto n = NegotiateFormat(f, {{640, 480}, PixelOutput::kBgr24, {}});
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(n->source_fourcc, kFourCCYuyv);
  EXPECT_TRUE(n->converted);
}

TEST(NegotiateFormat, RawFollowsThePreferenceOrder) {
  const auto yuyv =
      NegotiateFormat(Webcam(), {{640, 480}, PixelOutput::kRaw, {kFourCCYuyv, kFourCCMjpeg}});
  ASSERT_TRUE(yuyv.ok());
  EXPECT_EQ(yuyv->fourcc, kFourCCYuyv);
  EXPECT_FALSE(yuyv->converted);
  const auto mjpg =
      NegotiateFormat(Webcam(), {{640, 480}, PixelOutput::kRaw, {kFourCCMjpeg, kFourCCYuyv}});
  ASSERT_TRUE(mjpg.ok());
  EXPECT_EQ(mjpg->fourcc, kFourCCMjpeg);
  // An exact size in the second choice beats a scaled one in the first.
  const auto hd =
      NegotiateFormat(Webcam(), {{1280, 720}, PixelOutput::kRaw, {kFourCCYuyv, kFourCCMjpeg}});
  ASSERT_TRUE(hd.ok());
  EXPECT_EQ(hd->fourcc, kFourCCMjpeg);
}

TEST(NegotiateFormat, ContinuousRangesGiveTheRequestedSize) {
  std::vector<DeviceFormat> f = {{kFourCCYuyv, "YUYV", false, false, {{48, 4096, 2, 32, 2160, 2}}}};
  const auto n = NegotiateFormat(f, {{720, 180}, PixelOutput::kBgr24, {}});
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(n->size, (FrameSize{720, 180}));
  EXPECT_TRUE(n->exact_size);
}

TEST(NegotiateFormat, NoSizeListMeansAskTheDriver) {
  std::vector<DeviceFormat> f = {{kFourCCBgr24, "BGR24", false, false, {}}};
  const auto n = NegotiateFormat(f, {{640, 480}, PixelOutput::kBgr24, {}});
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(n->size, (FrameSize{640, 480}));
  EXPECT_FALSE(n->converted);
}

TEST(NegotiateFormat, ClearErrorsWhenNothingFits) {
  std::vector<DeviceFormat> h264 = {{MakeFourCC('H', '2', '6', '4'),
                                     "H.264",
                                     true,
                                     false,
                                     {FrameSizeRange::Discrete(1920, 1080)}}};
  const auto bgr = NegotiateFormat(h264, {{640, 480}, PixelOutput::kBgr24, {}});
  ASSERT_FALSE(bgr.ok());
  EXPECT_EQ(bgr.status().code(), EINVAL);
  EXPECT_NE(bgr.status().message().find("H264"), std::string::npos) << bgr.status().message();
  const auto raw = NegotiateFormat(Webcam(), {{640, 480}, PixelOutput::kRaw, {kFourCCGrey}});
  ASSERT_FALSE(raw.ok());
  EXPECT_NE(raw.status().message().find("GREY"), std::string::npos);
  EXPECT_NE(raw.status().message().find("YUYV"), std::string::npos);  // says what there is
  EXPECT_FALSE(NegotiateFormat({}, {{640, 480}, PixelOutput::kBgr24, {}}).ok());
  EXPECT_FALSE(NegotiateFormat(Webcam(), {{0, 480}, PixelOutput::kBgr24, {}}).ok());
}

TEST(SizeDistance, IsSymmetricInScale) {
  EXPECT_EQ(SizeDistance({640, 480}, {640, 480}), 0.0);
  EXPECT_NEAR(SizeDistance({320, 240}, {640, 480}), SizeDistance({1280, 960}, {640, 480}), 1e-12);
}

}  // namespace
}  // namespace omninav
