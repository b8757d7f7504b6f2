#include "drivers/sim/sim_frame_source.h"

#include <gtest/gtest.h>

#include <cerrno>
#include <thread>

#include "tests/drivers/sim/test_util.h"

namespace omninav::sim {
namespace {

using std::chrono::milliseconds;

class SimFrameSourceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto w = LoadWorld(testing::WorldPath("small.json"));
    ASSERT_TRUE(w.ok()) << w.status().message();
    world_ = std::make_unique<World>(std::move(w).value());
  }
  std::unique_ptr<World> world_;
  SimClock clock_;
};

TEST_F(SimFrameSourceTest, RendersAtThePoseOfTheStampAndSkipsLateFrames) {
  std::vector<Timestamp> asked;
  SimFrameSource src(*world_, OmniCalibration{}, OmniRenderOptions{}, clock_, milliseconds(100),
                     [&](Timestamp t, Pose2D& pose, SceneState& scene) {
                       asked.push_back(t);
                       pose = {1.0 + ToSeconds(t) * 0.1, 1.0, 0.0};
                       scene.noise_seed = static_cast<uint64_t>(t.count());
                       return Status::Ok();
                     });
  Frame f;
  EXPECT_EQ(src.next(f, milliseconds(0)).code(), EAGAIN);
  ASSERT_TRUE(src.start().ok());
  // Not due yet and a zero timeout on the sim clock: nothing.
  EXPECT_EQ(src.next(f, milliseconds(0)).code(), ETIMEDOUT);
  clock_.advance(milliseconds(100));
  ASSERT_TRUE(src.next(f, milliseconds(0)).ok());
  EXPECT_EQ(f.stamp, milliseconds(100));
  EXPECT_EQ(f.sequence, 1u);
  EXPECT_EQ(f.image.cols, 640);
  EXPECT_EQ(f.image.type(), CV_8UC3);
  // The caller is 350 ms late: frames at 200 and 300 ms are dropped, the one at 400 ms delivered.
  clock_.advance(milliseconds(350));
  ASSERT_TRUE(src.next(f, milliseconds(0)).ok());
  EXPECT_EQ(f.stamp, milliseconds(400));
  EXPECT_EQ(f.sequence, 4u);
  ASSERT_EQ(asked.size(), 2u);
  EXPECT_EQ(asked[1], milliseconds(400));
}

TEST_F(SimFrameSourceTest, WaitsOnTheSimClockAndFailsOnShutdown) {
  SimFrameSource src(*world_, OmniCalibration{}, OmniRenderOptions{}, clock_, milliseconds(50),
                     [](Timestamp, Pose2D& pose, SceneState&) {
                       pose = {1.0, 1.0, 0.0};
                       return Status::Ok();
                     });
  ASSERT_TRUE(src.start().ok());
  Frame f;
  Status got;
  std::thread capture([&] { got = src.next(f, milliseconds(1000)); });
  // The capture thread sleeps until the stepper reaches 50 ms of simulated time.
  while (clock_.now() < milliseconds(50)) clock_.advance(milliseconds(10));
  capture.join();
  EXPECT_TRUE(got.ok()) << got.message();
  EXPECT_EQ(f.stamp, milliseconds(50));
  clock_.shutdown();
  EXPECT_EQ(src.next(f, milliseconds(1000)).code(), ECANCELED);
}

TEST_F(SimFrameSourceTest, CallbackAndRendererErrorsPropagate) {
  SimFrameSource bad_light(*world_, OmniCalibration{}, OmniRenderOptions{}, clock_,
                           milliseconds(10), [](Timestamp, Pose2D&, SceneState& s) {
                             s.light = "disco";
                             return Status::Ok();
                           });
  ASSERT_TRUE(bad_light.start().ok());
  clock_.advance(milliseconds(10));
  Frame f;
  EXPECT_EQ(bad_light.next(f, milliseconds(0)).code(), EINVAL);
  SimFrameSource no_pose(*world_, OmniCalibration{}, OmniRenderOptions{}, clock_, milliseconds(10),
                         [](Timestamp, Pose2D&, SceneState&) { return Status(EIO, "no pose"); });
  ASSERT_TRUE(no_pose.start().ok());
  clock_.advance(milliseconds(10));
  EXPECT_EQ(no_pose.next(f, milliseconds(0)).code(), EIO);
}

}  // namespace
}  // namespace omninav::sim
