#include "drivers/camera/device_locator.h"

#include <linux/videodev2.h>
#include <unistd.h>

#include <filesystem>

#include <gtest/gtest.h>

namespace omninav {
namespace {

namespace fs = std::filesystem;

std::vector<VideoDeviceInfo> Devices() {
  constexpr uint32_t kCap = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
  return {
      {"/dev/video0", "uvcvideo", "HD Pro Webcam C920", "usb-0000:00:14.0-1", kCap},
      {"/dev/video1", "uvcvideo", "HD Pro Webcam C920", "usb-0000:00:14.0-1",
       V4L2_CAP_META_CAPTURE},
      {"/dev/video2", "vivid", "vivid", "platform:vivid-000", kCap},
      {"/dev/video9", "v4l2 loopback", "omninav-loop-a", "platform:v4l2loopback-000",
       kCap | V4L2_CAP_VIDEO_OUTPUT},
      {"/dev/video10", "v4l2 loopback", "omninav-loop-b", "platform:v4l2loopback-001",
       kCap | V4L2_CAP_VIDEO_OUTPUT},
  };
}

TEST(DeviceSelector, ParsesEveryForm) {
  EXPECT_EQ(DeviceSelector::Parse("/dev/video0")->kind, DeviceSelector::Kind::kPath);
  const auto id = DeviceSelector::Parse("by-id:usb-046d_C920-video-index0");
  ASSERT_TRUE(id.ok());
  EXPECT_EQ(id->kind, DeviceSelector::Kind::kById);
  EXPECT_EQ(id->value, "usb-046d_C920-video-index0");
  EXPECT_EQ(DeviceSelector::Parse("by-path:pci-0000:00:14.0-usb-0:1:1.0-video-index0")->kind,
            DeviceSelector::Kind::kByPath);
  EXPECT_EQ(DeviceSelector::Parse("card:vivid")->kind, DeviceSelector::Kind::kCard);
  EXPECT_EQ(DeviceSelector::Parse("bus:platform:vivid-000")->value, "platform:vivid-000");
  EXPECT_EQ(DeviceSelector::Parse("bus:platform:vivid-000")->ToString(), "bus:platform:vivid-000");
  for (const char* bad : {"", "video0", "card:", "by-id:", "usb:1"}) {
    const auto r = DeviceSelector::Parse(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.status().code(), EINVAL);
  }
}

TEST(MatchDevice, ByCardExactThenUniqueSubstringWithTheCapability) {
  const auto sel = [](const char* s) { return DeviceSelector::Parse(s).value(); };
  EXPECT_EQ(MatchDevice(sel("card:vivid"), Devices(), V4L2_CAP_VIDEO_CAPTURE).value(),
            "/dev/video2");
  // The C920's metadata node has the same card name but no capture capability.
  EXPECT_EQ(MatchDevice(sel("card:C920"), Devices(), V4L2_CAP_VIDEO_CAPTURE).value(),
            "/dev/video0");
  EXPECT_EQ(MatchDevice(sel("card:omninav-loop-b"), Devices(), V4L2_CAP_VIDEO_OUTPUT).value(),
            "/dev/video10");
  const auto ambiguous = MatchDevice(sel("card:omninav-loop"), Devices(), V4L2_CAP_VIDEO_CAPTURE);
  ASSERT_FALSE(ambiguous.ok());
  EXPECT_EQ(ambiguous.status().code(), EINVAL);
  EXPECT_NE(ambiguous.status().message().find("ambiguous"), std::string::npos);
  const auto none = MatchDevice(sel("card:vivid"), Devices(), V4L2_CAP_VIDEO_OUTPUT);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().code(), ENOENT);
  EXPECT_NE(none.status().message().find("/dev/video2"), std::string::npos);  // lists candidates
}

TEST(MatchDevice, ByBusInfoIsExact) {
  const auto sel = DeviceSelector::Parse("bus:platform:v4l2loopback-001").value();
  EXPECT_EQ(MatchDevice(sel, Devices(), V4L2_CAP_VIDEO_CAPTURE).value(), "/dev/video10");
  const auto partial = DeviceSelector::Parse("bus:platform:v4l2loopback").value();
  EXPECT_FALSE(MatchDevice(partial, Devices(), V4L2_CAP_VIDEO_CAPTURE).ok());
}

class LocatorDirs : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("omninav_locator_" + std::to_string(getpid()));
    fs::create_directories(root_ / "by-id");
    fs::create_directories(root_ / "dev");
    paths_.dev_dir = (root_ / "dev").string();
    paths_.by_id_dir = (root_ / "by-id").string();
    paths_.by_path_dir = (root_ / "by-path").string();
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path root_;
  LocatorPaths paths_;
};

TEST_F(LocatorDirs, UdevNamesResolveThroughTheirSymlinks) {
  // /dev/null stands in for a device node: a real character device on every machine.
  fs::create_symlink("/dev/null", root_ / "by-id" / "usb-Cam-video-index0");
  const auto r = ResolveDevice(DeviceSelector::Parse("by-id:usb-Cam-video-index0").value(),
                               V4L2_CAP_VIDEO_CAPTURE, paths_);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(*r, "/dev/null");
}

TEST_F(LocatorDirs, MissingNamesAndNonDevicesAreClearErrors) {
  const auto missing = ResolveDevice(DeviceSelector::Parse("by-id:usb-Nope-video-index0").value(),
                                     V4L2_CAP_VIDEO_CAPTURE, paths_);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), ENOENT);
  EXPECT_NE(missing.status().message().find("usb-Nope"), std::string::npos);
  const fs::path file = root_ / "plain-file";
  {
    FILE* f = fopen(file.c_str(), "w");
    ASSERT_NE(f, nullptr);
    fclose(f);
  }
  const auto notdev =
      ResolveDevice(DeviceSelector::Parse(file.string()).value(), V4L2_CAP_VIDEO_CAPTURE, paths_);
  ASSERT_FALSE(notdev.ok());
  EXPECT_EQ(notdev.status().code(), ENOTTY);
  // card: on a /dev without video nodes finds nothing and says so.
  const auto nocard =
      ResolveDevice(DeviceSelector::Parse("card:vivid").value(), V4L2_CAP_VIDEO_CAPTURE, paths_);
  ASSERT_FALSE(nocard.ok());
  EXPECT_EQ(nocard.status().code(), ENOENT);
}

TEST(ProbeDevice, NonV4l2CharacterDeviceIsRejected) {
  const auto r = ProbeDevice("/dev/null");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ENOTTY);
  EXPECT_NE(r.status().message().find("not a V4L2 device"), std::string::npos);
  const auto gone = ProbeDevice("/dev/omninav-no-such-video");
  ASSERT_FALSE(gone.ok());
  EXPECT_EQ(gone.status().code(), ENOENT);
}

}  // namespace
}  // namespace omninav
