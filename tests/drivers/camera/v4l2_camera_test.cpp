// What V4l2Camera and V4l2Output do without a device: clear errors, nothing opened. The
// streaming paths run against vivid and v4l2loopback in v4l2_hil_test.cpp (HIL VM).
#include "drivers/camera/v4l2_camera.h"

#include <gtest/gtest.h>

#include "drivers/camera/v4l2_output.h"

namespace omninav {
namespace {

using namespace std::chrono_literals;

V4l2CameraOptions On(const char* device) {
  V4l2CameraOptions o;
  o.device = device;
  return o;
}

TEST(V4l2Camera, NonExistentDeviceIsAClearError) {
  V4l2Camera cam(On("/dev/omninav-no-such-camera"));
  const Status st = cam.start();
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.code(), ENOENT);
  EXPECT_NE(st.message().find("/dev/omninav-no-such-camera"), std::string::npos) << st.message();
  EXPECT_FALSE(cam.streaming());
  Frame f;
  const Status n = cam.next(f, 1ms);
  EXPECT_EQ(n.code(), EINVAL);  // next() before a successful start()
  EXPECT_NE(n.message().find("before start"), std::string::npos);
}

TEST(V4l2Camera, BadSelectorsAndNonCameras) {
  EXPECT_EQ(V4l2Camera(On("video0")).start().code(), EINVAL);
  EXPECT_EQ(V4l2Camera(On("by-id:")).start().code(), EINVAL);
  const Status null_dev = V4l2Camera(On("/dev/null")).start();
  EXPECT_EQ(null_dev.code(), ENOTTY) << null_dev.ToString();
  EXPECT_NE(null_dev.message().find("not a V4L2 device"), std::string::npos);
  V4l2CameraOptions o = On("/dev/null");
  o.buffer_count = 0;
  EXPECT_EQ(V4l2Camera(o).start().code(), EINVAL);
}

TEST(V4l2Output, ErrorsWithoutADevice) {
  V4l2OutputOptions o;
  o.device = "/dev/omninav-no-such-loopback";
  V4l2Output out(o);
  const Status st = out.open();
  EXPECT_EQ(st.code(), ENOENT) << st.ToString();
  EXPECT_FALSE(out.is_open());
  EXPECT_EQ(out.write(cv::Mat(480, 640, CV_8UC3)).code(), EBADF);
  o.fourcc = MakeFourCC('H', '2', '6', '4');
  EXPECT_EQ(V4l2Output(o).open().code(), EINVAL);
  o.fourcc = kFourCCBgr24;
  o.device = "/dev/null";
  EXPECT_EQ(V4l2Output(o).open().code(), ENOTTY);
}

}  // namespace
}  // namespace omninav
