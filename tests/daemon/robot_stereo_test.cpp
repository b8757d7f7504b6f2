// RobotStereo (robot mode's obstacle thread) on a rendered stereo pair: two FrameSources that
// deliver the simulator's left and right images (as two V4L2 cameras would, same exposure time),
// the robot's pan axis 1.2 m in front of a textured wall. The grid must mark the wall (not the
// floor before it) in the odometry frame, and the pan angle must rotate where it lands.
#include <gtest/gtest.h>

#include <memory>
#include <thread>

#include "daemon/runtime/robot_stereo.h"
#include "drivers/base/clock.h"
#include "drivers/sim/stereo_renderer.h"
#include "drivers/sim/world.h"

namespace omninav {
namespace {

// One side of a rendered pair. Frames carry a synthetic time line (100 ms apart, both sides the
// same), so the pairing is exact and nothing waits on the real clock.
class RenderedSide final : public FrameSource {
 public:
  RenderedSide(const sim::StereoFrame& frame, bool left) : frame_(frame), left_(left) {}
  Status start() override { return Status::Ok(); }
  void stop() override {}
  Status next(Frame& out, Duration) override {
    out.image = left_ ? frame_.left : frame_.right;
    out.sequence = ++seq_;
    out.stamp = std::chrono::milliseconds(100) * static_cast<int64_t>(seq_);
    return Status::Ok();
  }

 private:
  const sim::StereoFrame& frame_;
  bool left_;
  uint64_t seq_ = 0;
};

std::string Source(const std::string& rel) {
  const char* d = std::getenv("OMNINAV_SOURCE_DIR");
  return std::string(d ? d : OMNINAV_TEST_SOURCE_DIR) + "/" + rel;
}

// Runs the worker until it has folded `pairs` stereo frames into the grid; returns the grid.
obstacle::ObstacleSnapshot RunStereo(double pan_rad, uint64_t pairs) {
  auto world = sim::LoadWorld(Source("etc/worlds/small.json"));
  EXPECT_TRUE(world.ok());
  StereoConfig c;  // the defaults are the simulated pair's geometry
  sim::StereoRenderer renderer(*world, SimStereoOptionsFromConfig(c));
  sim::StereoFrame frame;
  // Room A's north wall (y = 4, noise-textured) ahead: facing +y at y = 2.65 the pan axis (0.15 m
  // ahead) is 1.2 m from it; the west wall (x = 0) is 1.5 m to the left.
  EXPECT_TRUE(renderer.Render({1.5, 2.65, 1.5707963267948966}, pan_rad, {}, frame).ok());
  RenderedSide left(frame, true), right(frame, false);
  Perception p;
  ControlView v{};
  v.pan_rad = pan_rad;  // commanded; no measured pan (no head drive in this test)
  p.view.write(v);
  auto stereo = RobotStereo::Create(p, left, right, c);
  EXPECT_TRUE(stereo.ok()) << stereo.status().ToString();
  std::thread t([&] { (*stereo)->Run(); });
  MonotonicClock clock;
  const Timestamp end = clock.now() + std::chrono::seconds(60);
  while ((*stereo)->pairs() < pairs && clock.now() < end)
    clock.sleep_until(clock.now() + std::chrono::milliseconds(5));
  (*stereo)->RequestStop();
  t.join();
  EXPECT_GE((*stereo)->pairs(), pairs);
  auto snap = p.obstacles.read();
  EXPECT_TRUE(snap.has_value());
  return snap.value_or(obstacle::ObstacleSnapshot{});
}

// Occupied cells in a box of the odometry frame (the robot at its origin, facing +x).
int Occupied(const obstacle::ObstacleSnapshot& s, double x0, double x1, double y0, double y1) {
  int n = 0;
  for (double x = x0; x < x1; x += s.cell_m)
    for (double y = y0; y < y1; y += s.cell_m) n += s.OccupiedAt(x, y) ? 1 : 0;
  return n;
}

TEST(RobotStereo, MarksTheWallAheadNotTheFloor) {
  const obstacle::ObstacleSnapshot s = RunStereo(0.0, 3);
  ASSERT_TRUE(s.valid);
  // The wall is 1.2 m ahead of the pan axis, 1.35 m ahead of the robot's centre.
  EXPECT_GT(Occupied(s, 1.25, 1.45, -0.4, 0.4), 5) << s.occupied_count << " occupied in all";
  EXPECT_EQ(Occupied(s, 0.2, 1.15, -1.0, 1.0), 0) << "the floor before the wall is free";
}

TEST(RobotStereo, PanTurnsWhereTheWallLands) {
  // Head panned 0.8 rad left: with its +-45 degree view it sees the wall ahead to the left
  // (y > 0), nothing to the right of the robot's axis.
  const obstacle::ObstacleSnapshot s = RunStereo(0.8, 3);
  ASSERT_TRUE(s.valid);
  EXPECT_GT(Occupied(s, 1.25, 1.45, 0.2, 1.5), 5);
  EXPECT_EQ(Occupied(s, 0.2, 1.6, -1.5, -0.3), 0);
}

}  // namespace
}  // namespace omninav
