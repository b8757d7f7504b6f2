// Camera drivers against real kernel drivers, inside the HIL VM (label hil_guest): vivid at
// /dev/video0 (a V4L2 capture driver with test patterns) and v4l2loopback at /dev/video9 and
// /dev/video10 (frames written by one fd come out of another). See tests/hil/README.md.
#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "drivers/base/unique_fd.h"
#include "drivers/camera/stereo_pair.h"
#include "drivers/camera/v4l2_camera.h"
#include "drivers/camera/v4l2_output.h"
#include "drivers/sim/omni_renderer.h"
#include "drivers/sim/world.h"
#include "tests/drivers/camera/test_pattern.h"

namespace omninav {
namespace {

using namespace std::chrono_literals;
using testing::PatternIndex;
using testing::TestPattern;

constexpr const char* kVivid = "/dev/video0";
constexpr const char* kLoopA = "/dev/video9";
constexpr const char* kLoopB = "/dev/video10";
// The VM emulates its CPUs: allow generous waits (they bound the test, they do not pace it).
constexpr Duration kFrameTimeout = 5s;

Timestamp MonoNow() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return Timestamp{static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec};
}

class CameraHil : public ::testing::Test {
 protected:
  void SetUp() override {
    if (std::getenv("OMNINAV_HIL_GUEST") == nullptr)
      FAIL() << "hil_guest test run outside the HIL VM: run the 'hil' test (tests/hil/README.md)";
  }
};

double MeanAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  const cv::Scalar m = cv::mean(d);
  return (m[0] + m[1] + m[2]) / 3.0;
}

// Sets vivid's "Disconnect" button: the driver acts as if unplugged until every fd is closed.
void VividDisconnect(const char* path) {
  UniqueFd fd(open(path, O_RDWR | O_CLOEXEC));
  ASSERT_TRUE(fd.valid()) << strerror(errno);
  v4l2_queryctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
  while (ioctl(fd.get(), VIDIOC_QUERYCTRL, &q) == 0) {
    if (std::string(reinterpret_cast<const char*>(q.name)) == "Disconnect") {
      v4l2_control c{q.id, 1};
      ASSERT_EQ(ioctl(fd.get(), VIDIOC_S_CTRL, &c), 0) << strerror(errno);
      return;
    }
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
  }
  FAIL() << "vivid has no Disconnect control";
}

TEST_F(CameraHil, VividNegotiatesYuyvAndStreamsWithIncreasingTimestamps) {
  V4l2CameraOptions o;
  o.device = kVivid;
  o.width_px = 640;
  o.height_px = 480;
  o.output = PixelOutput::kRaw;
  o.raw_preference = {kFourCCYuyv};
  V4l2Camera cam(o);
  ASSERT_TRUE(cam.start().ok());
  EXPECT_EQ(cam.device_info().driver, "vivid");
  EXPECT_EQ(cam.format().fourcc, kFourCCYuyv);
  EXPECT_FALSE(cam.format().converted);
  EXPECT_TRUE(cam.format().exact_size);
  EXPECT_EQ(cam.width_px(), 640);
  EXPECT_EQ(cam.height_px(), 480);
  bool lists_yuyv = false;
  for (const DeviceFormat& f : cam.device_formats()) lists_yuyv |= f.fourcc == kFourCCYuyv;
  EXPECT_TRUE(lists_yuyv) << DescribeFormats(cam.device_formats());

  Frame f;
  Timestamp last{0};
  uint64_t last_seq = 0, first_seq = 0;
  for (int i = 0; i < 8; ++i) {
    const Status st = cam.next(f, kFrameTimeout);
    ASSERT_TRUE(st.ok()) << st.ToString();
    const Timestamp now = MonoNow();
    EXPECT_EQ(f.image.type(), CV_8UC2);
    EXPECT_EQ(f.image.cols, 640);
    EXPECT_EQ(f.image.rows, 480);
    // vivid stamps the nominal end of each frame (stream start + (sequence + 1) * period), which
    // can run ahead of the clock when its thread is late under emulation: check it is on the
    // monotonic time line, not that it is in the past.
    EXPECT_LT(std::chrono::abs(f.stamp - now), 2s)
        << "stamp " << f.stamp.count() << " now " << now.count();
    if (i > 0) {
      EXPECT_GT(f.stamp, last);
      EXPECT_GT(f.sequence, last_seq);
    }
    if (i == 0) first_seq = f.sequence;
    last = f.stamp;
    last_seq = f.sequence;
  }
  // Frames the driver made while we were not looking show up as sequence gaps.
  EXPECT_EQ(cam.stats().dropped, last_seq - first_seq - 7);
  // vivid flags its buffers V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC.
  EXPECT_EQ(cam.stats().driver_stamps, 8u);
  EXPECT_EQ(cam.stats().frames, 8u);
  cam.stop();
}

TEST_F(CameraHil, VividBgrThroughLibv4l2AndOpenByCardName) {
  V4l2CameraOptions o;
  o.device = "card:vivid";
  o.width_px = 320;
  o.height_px = 240;  // vivid's webcam input lists 320x180 and 640x360/480: the closest is taken
  o.output = PixelOutput::kBgr24;
  V4l2Camera cam(o);
  const Status st = cam.start();
  ASSERT_TRUE(st.ok()) << st.ToString();
  EXPECT_EQ(cam.device_path(), kVivid);
  EXPECT_EQ(cam.format().fourcc, kFourCCBgr24);
  Frame f;
  ASSERT_TRUE(cam.next(f, kFrameTimeout).ok());
  EXPECT_EQ(f.image.type(), CV_8UC3);
  EXPECT_EQ(f.image.cols, cam.width_px());
  EXPECT_EQ(f.image.rows, cam.height_px());
  // vivid's default pattern is colour bars: not a flat image.
  cv::Scalar mean, stddev;
  cv::meanStdDev(f.image, mean, stddev);
  EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 30.0);
}

TEST_F(CameraHil, VividDisconnectIsDetectedAndCaptureReconnects) {
  V4l2CameraOptions o;
  o.device = kVivid;
  o.output = PixelOutput::kRaw;
  o.reopen_interval = 20ms;
  V4l2Camera cam(o);
  ASSERT_TRUE(cam.start().ok());
  Frame f;
  ASSERT_TRUE(cam.next(f, kFrameTimeout).ok());

  VividDisconnect(kVivid);
  // The open fd now fails (poll error / DQBUF ENODEV or EIO): next() reports ENODEV once.
  Status st;
  for (int i = 0; i < 20; ++i) {
    st = cam.next(f, kFrameTimeout);
    if (!st.ok()) break;  // frames already queued before the disconnect may still come out
  }
  ASSERT_EQ(st.code(), ENODEV) << st.ToString();
  EXPECT_FALSE(cam.streaming());
  EXPECT_EQ(cam.stats().disconnects, 1u);
  // With every fd closed vivid is "plugged in" again; the next call reopens and streams.
  st = cam.next(f, kFrameTimeout);
  ASSERT_TRUE(st.ok()) << st.ToString();
  EXPECT_TRUE(cam.streaming());
  EXPECT_EQ(cam.stats().reconnects, 1u);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(cam.next(f, kFrameTimeout).ok());
}

// Writes frames into a loopback device and checks each captured frame is byte-identical to the
// written frame its index names; returns how many were checked.
int ExpectLoopbackRoundTrip(V4l2Output& out, V4l2Camera& cam, uint32_t first, int count) {
  Frame f;
  int checked = 0;
  for (int i = 0; i < count; ++i) {
    const uint32_t index = first + static_cast<uint32_t>(i);
    const cv::Mat written = TestPattern(640, 480, index);
    const Status ws = out.write(written);
    EXPECT_TRUE(ws.ok()) << ws.ToString();
    const Status st = cam.next(f, kFrameTimeout);
    EXPECT_TRUE(st.ok()) << st.ToString();
    if (!st.ok()) return checked;
    // The capture gets the newest frame: the one just written.
    EXPECT_EQ(PatternIndex(f.image), index);
    EXPECT_EQ(f.image.type(), CV_8UC3);
    EXPECT_EQ(f.image.size(), written.size());
    if (f.image.size() == written.size()) {
      EXPECT_EQ(std::memcmp(f.image.data, written.data, written.total() * written.elemSize()), 0)
          << "captured bytes differ from the written frame " << index;
    }
    ++checked;
  }
  return checked;
}

V4l2OutputOptions LoopOut(const char* dev) {
  V4l2OutputOptions o;
  o.device = dev;
  o.width_px = 640;
  o.height_px = 480;
  o.fourcc = kFourCCBgr24;
  return o;
}

V4l2CameraOptions LoopIn(const char* dev) {
  V4l2CameraOptions o;
  o.device = dev;
  o.width_px = 640;
  o.height_px = 480;
  o.output = PixelOutput::kBgr24;
  o.stall_timeout = 1s;
  o.reopen_interval = 20ms;
  return o;
}

// A new v4l2loopback reader first gets the frame written before it started (the writer has to
// write one before a reader can set its format); take it, so writes and reads go in lockstep.
void ExpectPrimingFrame(V4l2Camera& cam, uint32_t index, bool exact = true) {
  Frame f;
  const Status st = cam.next(f, kFrameTimeout);
  ASSERT_TRUE(st.ok()) << st.ToString();
  if (exact) {
    EXPECT_EQ(PatternIndex(f.image), index);
  }
}

TEST_F(CameraHil, LoopbackFramesComeOutByteIdentical) {
  V4l2Output out(LoopOut(kLoopA));
  Status st = out.open();
  ASSERT_TRUE(st.ok()) << st.ToString();
  // v4l2loopback lets a reader in only once a writer has set the format and written a frame.
  ASSERT_TRUE(out.write(TestPattern(640, 480, 0)).ok());
  V4l2Camera cam(LoopIn(kLoopA));
  st = cam.start();
  ASSERT_TRUE(st.ok()) << st.ToString();
  EXPECT_EQ(cam.format().fourcc, kFourCCBgr24);
  EXPECT_FALSE(cam.format().converted);
  ExpectPrimingFrame(cam, 0);
  EXPECT_EQ(ExpectLoopbackRoundTrip(out, cam, 1, 10), 10);
  EXPECT_EQ(cam.stats().dropped, 0u);
}

TEST_F(CameraHil, LoopbackYuyvIsConvertedToBgrByLibv4l2) {
  V4l2OutputOptions oo = LoopOut(kLoopA);
  oo.fourcc = kFourCCYuyv;
  V4l2Output out(oo);
  ASSERT_TRUE(out.open().ok());
  std::vector<cv::Mat> bgr, yuyv;
  for (uint32_t i = 0; i < 4; ++i) {
    bgr.push_back(TestPattern(640, 480, i));
    // BGR -> YUYV by hand (BT.601 limited range, what libv4lconvert assumes).
    cv::Mat yuv;
    cv::cvtColor(bgr.back(), yuv, cv::COLOR_BGR2YUV);
    cv::Mat packed(480, 640, CV_8UC2);
    for (int y = 0; y < 480; ++y)
      for (int x = 0; x < 640; x += 2) {
        const cv::Vec3b a = yuv.at<cv::Vec3b>(y, x), b = yuv.at<cv::Vec3b>(y, x + 1);
        packed.at<cv::Vec2b>(y, x) = {a[0], static_cast<uint8_t>((a[1] + b[1]) / 2)};
        packed.at<cv::Vec2b>(y, x + 1) = {b[0], static_cast<uint8_t>((a[2] + b[2]) / 2)};
      }
    yuyv.push_back(packed);
  }
  ASSERT_TRUE(out.write(yuyv[0]).ok());
  V4l2Camera cam(LoopIn(kLoopA));
  Status st = cam.start();
  ASSERT_TRUE(st.ok()) << st.ToString();
  EXPECT_TRUE(cam.format().converted);
  EXPECT_EQ(cam.format().source_fourcc, kFourCCYuyv);
  ExpectPrimingFrame(cam, 0, false);
  Frame f;
  for (size_t i = 1; i < yuyv.size(); ++i) {
    ASSERT_TRUE(out.write(yuyv[i]).ok());
    ASSERT_TRUE(cam.next(f, kFrameTimeout).ok());
    ASSERT_EQ(f.image.type(), CV_8UC3);
    // Lossy (chroma subsampling, range): close to the frame written, far from the others.
    const double here = MeanAbsDiff(f.image, bgr[i]);
    const double other = MeanAbsDiff(f.image, bgr[(i + 1) % bgr.size()]);
    EXPECT_LT(here, 15.0);
    EXPECT_LT(here * 3, other);
  }
}

TEST_F(CameraHil, LoopbackMjpegIsDecodedByLibv4l2) {
  V4l2OutputOptions oo = LoopOut(kLoopA);
  oo.fourcc = kFourCCMjpeg;
  V4l2Output out(oo);
  ASSERT_TRUE(out.open().ok());
  const auto jpeg = [](const cv::Mat& bgr) {
    std::vector<uint8_t> bytes;
    cv::imencode(".jpg", bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, 90});
    return cv::Mat(bytes, true).reshape(1, 1);
  };
  ASSERT_TRUE(out.write(jpeg(TestPattern(640, 480, 0))).ok());
  V4l2Camera cam(LoopIn(kLoopA));
  Status st = cam.start();
  ASSERT_TRUE(st.ok()) << st.ToString();
  EXPECT_TRUE(cam.format().converted);
  EXPECT_EQ(cam.format().source_fourcc, kFourCCMjpeg);
  ExpectPrimingFrame(cam, 0, false);
  Frame f;
  for (uint32_t i = 1; i < 4; ++i) {
    const cv::Mat bgr = TestPattern(640, 480, i);
    ASSERT_TRUE(out.write(jpeg(bgr)).ok());
    st = cam.next(f, kFrameTimeout);
    ASSERT_TRUE(st.ok()) << st.ToString();
    ASSERT_EQ(f.image.size(), bgr.size());
    const double here = MeanAbsDiff(f.image, bgr);
    EXPECT_LT(here, 15.0);
    EXPECT_LT(here * 3, MeanAbsDiff(f.image, TestPattern(640, 480, i + 1)));
  }
}

// The simulator's path into HIL: rendered omni frames written into v4l2loopback come out of the
// capture side byte for byte. Rendering is slow in the VM, so three frames.
TEST_F(CameraHil, LoopbackCarriesRenderedOmniFramesByteIdentical) {
  const char* src = std::getenv("OMNINAV_SOURCE_DIR");
  ASSERT_NE(src, nullptr);
  auto world = sim::LoadWorld(std::string(src) + "/etc/worlds/small.json");
  ASSERT_TRUE(world.ok()) << world.status().ToString();
  OmniCalibration calib;  // 640x480
  sim::OmniRenderer renderer(*world, calib);
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 3; ++i) {
    sim::Pose2D pose = world->start;
    pose.heading_rad += 0.7 * i;  // turning in place: always a free pose
    sim::SceneState scene;
    scene.noise_seed = static_cast<uint64_t>(i + 1);
    cv::Mat img;
    const Status rs = renderer.Render(pose, scene, img);
    ASSERT_TRUE(rs.ok()) << rs.ToString();
    frames.push_back(img);
  }
  V4l2OutputOptions oo = LoopOut(kLoopA);
  oo.width_px = calib.image_width_px;
  oo.height_px = calib.image_height_px;
  V4l2Output out(oo);
  ASSERT_TRUE(out.open().ok());
  ASSERT_TRUE(out.write(frames[0]).ok());
  V4l2CameraOptions co = LoopIn(kLoopA);
  co.width_px = calib.image_width_px;
  co.height_px = calib.image_height_px;
  V4l2Camera cam(co);
  ASSERT_TRUE(cam.start().ok());
  Frame f;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (i > 0) {
      ASSERT_TRUE(out.write(frames[i]).ok());
    }
    const Status st = cam.next(f, kFrameTimeout);
    ASSERT_TRUE(st.ok()) << st.ToString();
    ASSERT_EQ(f.image.size(), frames[i].size());
    ASSERT_EQ(f.image.type(), CV_8UC3);
    EXPECT_EQ(std::memcmp(f.image.data, frames[i].data, frames[i].total() * 3), 0) << "frame " << i;
    // ... and not by accident: consecutive renders differ.
    EXPECT_NE(std::memcmp(f.image.data, frames[(i + 1) % 3].data, frames[i].total() * 3), 0);
  }
}

// Unloads and reloads v4l2loopback (the device nodes vanish and come back), as a USB camera
// does when it is pulled out and plugged in again.
void ReloadLoopbackModule() {
  ASSERT_EQ(syscall(SYS_delete_module, "v4l2loopback", O_NONBLOCK), 0)
      << "rmmod v4l2loopback: " << strerror(errno);
  ASSERT_NE(access(kLoopA, F_OK), 0) << kLoopA << " still there after rmmod";
  const char* ko = std::getenv("OMNINAV_HIL_V4L2LOOPBACK_KO");
  const char* args = std::getenv("OMNINAV_HIL_V4L2LOOPBACK_ARGS");
  ASSERT_NE(ko, nullptr);
  UniqueFd fd(open(ko, O_RDONLY | O_CLOEXEC));
  ASSERT_TRUE(fd.valid()) << ko << ": " << strerror(errno);
  ASSERT_EQ(syscall(SYS_finit_module, fd.get(), args ? args : "", 0), 0)
      << "insmod " << ko << ": " << strerror(errno);
}

TEST_F(CameraHil, LoopbackWriterGoneThenDeviceUnpluggedCaptureRecovers) {
  auto out = std::make_unique<V4l2Output>(LoopOut(kLoopA));
  ASSERT_TRUE(out->open().ok());
  ASSERT_TRUE(out->write(TestPattern(640, 480, 0)).ok());
  V4l2Camera cam(LoopIn(kLoopA));
  ASSERT_TRUE(cam.start().ok());
  ExpectPrimingFrame(cam, 0);
  EXPECT_EQ(ExpectLoopbackRoundTrip(*out, cam, 1, 3), 3);

  // 1. The writer goes away: no frames; after stall_timeout the capture declares the camera
  //    lost and closes its fd (ETIMEDOUT first if the caller's timeout is shorter).
  out.reset();
  Frame f;
  Status st = cam.next(f, 300ms);
  EXPECT_EQ(st.code(), ETIMEDOUT) << st.ToString();
  st = cam.next(f, kFrameTimeout);
  ASSERT_EQ(st.code(), ENODEV) << st.ToString();
  EXPECT_FALSE(cam.streaming());

  // 2. The device itself goes away and comes back (nothing holds it open now).
  ReloadLoopbackModule();
  if (HasFatalFailure()) return;
  // No writer yet: reopening fails (v4l2loopback has no format to give), next() says ENODEV.
  st = cam.next(f, 100ms);
  EXPECT_EQ(st.code(), ENODEV) << st.ToString();
  EXPECT_GT(cam.stats().reopen_failures, 0u);

  // 3. A writer again: the capture reconnects and frames are byte-identical again.
  out = std::make_unique<V4l2Output>(LoopOut(kLoopA));
  ASSERT_TRUE(out->open().ok());
  ASSERT_TRUE(out->write(TestPattern(640, 480, 100)).ok());
  st = cam.next(f, kFrameTimeout);
  ASSERT_TRUE(st.ok()) << st.ToString();
  EXPECT_EQ(cam.stats().reconnects, 1u);
  EXPECT_EQ(PatternIndex(f.image), 100u);
  EXPECT_EQ(ExpectLoopbackRoundTrip(*out, cam, 101, 3), 3);
}

TEST_F(CameraHil, StereoPairFromTwoLoopbacksIsPairedByTimestamp) {
  V4l2Output out_l(LoopOut(kLoopA)), out_r(LoopOut(kLoopB));
  ASSERT_TRUE(out_l.open().ok());
  ASSERT_TRUE(out_r.open().ok());
  ASSERT_TRUE(out_l.write(TestPattern(640, 480, 0)).ok());
  ASSERT_TRUE(out_r.write(TestPattern(640, 480, 0)).ok());
  V4l2Camera left(LoopIn(kLoopA)), right(LoopIn(kLoopB));
  StereoPairOptions so;
  so.max_skew = 200ms;  // both frames of a pair are written back to back (emulated CPU: slow)
  StereoPairSource stereo(left, right, so);
  ASSERT_TRUE(stereo.start().ok());
  StereoFrame pair;
  const Status primed = stereo.next(pair, kFrameTimeout);  // the two priming frames
  ASSERT_TRUE(primed.ok()) << primed.ToString() << " dropped left " << stereo.stats().dropped_left
                           << " right " << stereo.stats().dropped_right;
  EXPECT_EQ(PatternIndex(pair.left.image), 0u);
  EXPECT_EQ(PatternIndex(pair.right.image), 0u);
  for (uint32_t i = 1; i <= 5; ++i) {
    ASSERT_TRUE(out_l.write(TestPattern(640, 480, i)).ok());
    ASSERT_TRUE(out_r.write(TestPattern(640, 480, 1000 + i)).ok());
    const Status st = stereo.next(pair, kFrameTimeout);
    ASSERT_TRUE(st.ok()) << st.ToString();
    EXPECT_EQ(PatternIndex(pair.left.image), i);
    EXPECT_EQ(PatternIndex(pair.right.image), 1000 + i);
    EXPECT_GE(pair.skew, Duration::zero());  // right written after left
    EXPECT_LE(pair.skew, so.max_skew);
  }
  EXPECT_EQ(stereo.stats().pairs, 6u);
  stereo.stop();
}

}  // namespace
}  // namespace omninav
