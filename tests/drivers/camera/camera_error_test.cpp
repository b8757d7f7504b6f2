#include "drivers/camera/camera_error.h"

#include <cstring>

#include <gtest/gtest.h>

namespace omninav {
namespace {

TEST(CameraError, SaysWhatToCheck) {
  const Status missing = CameraError(ENOENT, "/dev/video7", "open");
  EXPECT_EQ(missing.code(), ENOENT);
  EXPECT_NE(missing.message().find("/dev/video7"), std::string::npos);
  EXPECT_NE(missing.message().find("open"), std::string::npos);
  EXPECT_NE(missing.message().find("plugged in"), std::string::npos);
  EXPECT_NE(CameraError(-EACCES, "/dev/video0", "open").message().find("video' group"),
            std::string::npos);
  EXPECT_EQ(CameraError(-EBUSY, "x", "y").code(), EBUSY);
  EXPECT_NE(CameraError(ENODEV, "x", "DQBUF").message().find("disconnected"), std::string::npos);
  EXPECT_NE(CameraError(ENOTTY, "x", "QUERYCAP").message().find("not a V4L2"), std::string::npos);
  // Unknown errors keep strerror; 0 is never OK.
  EXPECT_NE(CameraError(EOVERFLOW, "x", "y").message().find(std::strerror(EOVERFLOW)),
            std::string::npos);
  EXPECT_FALSE(CameraError(0, "x", "y").ok());
}

TEST(CameraError, DeviceLostErrors) {
  for (int e : {ENODEV, ENXIO, EIO, EPIPE, EBADF}) {
    EXPECT_TRUE(IsDeviceLost(e)) << e;
    EXPECT_TRUE(IsDeviceLost(-e)) << e;
  }
  for (int e : {EAGAIN, EINVAL, ETIMEDOUT, EBUSY, 0}) EXPECT_FALSE(IsDeviceLost(e)) << e;
}

}  // namespace
}  // namespace omninav
