// The vision flags of `omninav-bench homing` and `pipeline`: each sets its option, unset flags keep
// the library defaults, and malformed or out-of-range values are errors that name the flag.
#include "daemon/bench/vision_flags.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace omninav::bench {
namespace {

Result<Args> Parse(const std::vector<std::string>& argv) {
  return Args::Parse(argv, VisionValueFlags());
}

TEST(VisionFlagsTest, UnsetFlagsKeepTheDefaults) {
  auto args = Parse({});
  ASSERT_TRUE(args.ok());
  VisualHomingOptions o;
  ASSERT_TRUE(ApplyVisionFlags(*args, o).ok());
  const VisualHomingOptions d;
  EXPECT_EQ(o.panorama.width_px, d.panorama.width_px);
  EXPECT_EQ(o.features.contrast_threshold, d.features.contrast_threshold);
  EXPECT_EQ(o.rejection.max_bearing_residual_rad, d.rejection.max_bearing_residual_rad);
  EXPECT_EQ(o.rejection.max_abs_log2_scale_ratio, d.rejection.max_abs_log2_scale_ratio);
  EXPECT_EQ(o.ibvs.robust_iterations, d.ibvs.robust_iterations);
}

TEST(VisionFlagsTest, EachFlagSetsItsOption) {
  auto args = Parse({"--width", "1080", "--height", "270", "--contrast", "0.04", "--parallax", "60",
                     "--scale-octaves", "1.5", "--normalize", "stretch", "--ibvs-robust", "2",
                     "--max-features", "400", "--detection-scale", "0.5"});
  ASSERT_TRUE(args.ok()) << args.status().message();
  VisualHomingOptions o;
  ASSERT_TRUE(ApplyVisionFlags(*args, o).ok());
  EXPECT_EQ(o.panorama.width_px, 1080);
  EXPECT_EQ(o.panorama.height_px, 270);
  EXPECT_DOUBLE_EQ(o.features.contrast_threshold, 0.04);
  EXPECT_NEAR(o.rejection.max_bearing_residual_rad, RadFromDeg(60.0), 1e-12);
  EXPECT_DOUBLE_EQ(o.rejection.max_abs_log2_scale_ratio, 1.5);
  EXPECT_EQ(o.features.contrast, FeatureOptions::Contrast::kStretch);
  EXPECT_EQ(o.ibvs.robust_iterations, 2);
  EXPECT_EQ(o.features.max_features, 400);
  EXPECT_DOUBLE_EQ(o.features.detection_scale, 0.5);
  // The description names the new settings, so a benchmark's JSON records what it ran with.
  const std::string text = DescribeVision(o);
  EXPECT_NE(text.find("parallax 60 deg"), std::string::npos) << text;
  EXPECT_NE(text.find("scale within 1.5 octaves"), std::string::npos) << text;
}

TEST(VisionFlagsTest, BadValuesAreErrorsThatNameTheFlag) {
  const std::vector<std::vector<std::string>> bad = {
      {"--parallax", "0"},      {"--parallax", "181"},       {"--parallax", "wide"},
      {"--scale-octaves", "0"}, {"--scale-octaves", "11"},   {"--width", "10"},
      {"--normalize", "hdr"},   {"--max-features", "-1"},    {"--root-sift", "maybe"},
      {"--parallax", "nan"},    {"--scale-octaves", "-inf"},
  };
  for (const auto& argv : bad) {
    auto args = Parse(argv);
    ASSERT_TRUE(args.ok()) << argv[0];
    VisualHomingOptions o;
    const Status s = ApplyVisionFlags(*args, o);
    EXPECT_FALSE(s.ok()) << argv[0] << " " << argv[1];
    EXPECT_NE(s.message().find(argv[0].substr(2)), std::string::npos)
        << argv[0] << " " << argv[1] << ": " << s.message();
  }
}

}  // namespace
}  // namespace omninav::bench
