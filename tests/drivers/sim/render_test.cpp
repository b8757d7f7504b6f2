#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>

#include "drivers/sim/geometry.h"
#include "drivers/sim/omni_renderer.h"
#include "drivers/sim/people.h"
#include "drivers/sim/stereo_renderer.h"
#include "drivers/sim/world.h"
#include "tests/drivers/sim/test_util.h"

namespace omninav::sim {
namespace {

TEST(GeometryTest, RayHitsSegmentBoxCircle) {
  const auto h = RaySegment({0, 0}, {1, 0}, {2, -1}, {2, 1});
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, 2.0, 1e-12);
  EXPECT_NEAR(h->s, 0.5, 1e-12);
  EXPECT_FALSE(RaySegment({0, 0}, {-1, 0}, {2, -1}, {2, 1}));  // behind
  EXPECT_FALSE(RaySegment({0, 0}, {1, 0}, {2, 0.5}, {2, 1}));  // misses
  OrientedBox b{{3, 0}, 0.5, 0.5, kPi / 4};                    // a diamond
  const auto iv = RayBox({0, 0}, {1, 0}, b);
  ASSERT_TRUE(iv);
  EXPECT_NEAR(iv->t_in, 3 - 0.5 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(iv->t_out, 3 + 0.5 * std::sqrt(2.0), 1e-12);
  const auto c = RayCircle({0, 0}, {0, 1}, {0, 5}, 1);
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->t_in, 4, 1e-12);
  EXPECT_NEAR(PointBoxDistance({3, 2}, OrientedBox{{3, 0}, 0.5, 1, 0}), 1.0, 1e-12);
  EXPECT_NEAR(SegmentSegmentDistance({0, 0}, {1, 0}, {0.5, -1}, {0.5, 1}), 0.0, 1e-12);
  EXPECT_NEAR(SegmentSegmentDistance({0, 0}, {1, 0}, {2, -1}, {2, 1}), 1.0, 1e-12);
}

TEST(GeometryTest, WorldRayCastAndClearance) {
  auto w = LoadWorld(testing::WorldPath("small.json"));
  ASSERT_TRUE(w.ok()) << w.status().message();
  const auto d = w->CastRay2D({1, 1}, -kPi / 2);  // south wall at y = 0
  ASSERT_TRUE(d);
  EXPECT_NEAR(*d, 1.0, 1e-9);
  EXPECT_NEAR(w->Clearance({1, 1}), 1.0, 1e-9);
  EXPECT_TRUE(w->SegmentClear({4.2, 2.0}, {6.0, 2.0}, 0.3));   // through the doorway
  EXPECT_FALSE(w->SegmentClear({4.2, 3.0}, {6.0, 3.0}, 0.3));  // through the wall beside it
}

// A grey room with one red 0.6 m square picture centred at the mirror's height on the east wall.
World PictureRoom() {
  auto w = ParseWorld(R"({"walls": [
      {"from": [5, -3], "to": [5, 3], "base": {"procedural": "plain", "color": [128, 128, 128]},
       "texture": {"procedural": "plain", "color": [255, 0, 0], "width_m": 0.6, "height_m": 0.6,
                   "at": [2.7, 0.3]}},
      {"from": [5, 3], "to": [-5, 3]}, {"from": [-5, 3], "to": [-5, -3]},
      {"from": [-5, -3], "to": [5, -3]}], "start": [0, 0, 0]})",
                      "picture.json");
  EXPECT_TRUE(w.ok()) << w.status().message();
  return std::move(w).value();
}

bool IsRed(const cv::Mat& img, OmniPixel p) {
  const auto& c =
      img.at<cv::Vec3b>(static_cast<int>(std::lround(p.v)), static_cast<int>(std::lround(p.u)));
  return c[2] > 180 && c[1] < 80 && c[0] < 80;
}

// Angular width (rad) of the red picture seen along elevation 0 in the raw omni image.
double RedWidthRad(const cv::Mat& img, const OmniCalibration& cal) {
  int red = 0;
  const int n = 7200;
  for (int i = 0; i < n; ++i) {
    const auto p = cal.Project({-kPi + 2 * kPi * i / n, 0.0});
    if (p && IsRed(img, *p)) ++red;
  }
  return 2 * kPi * red / n;
}

TEST(OmniRendererTest, LandmarkShrinksWithDistanceAsGeometrySays) {
  const World w = PictureRoom();
  OmniCalibration cal;
  OmniRenderOptions o;
  o.noise_stddev_dn = 0;
  OmniRenderer r(w, cal, o);
  SceneState s;
  cv::Mat img;
  double prev = 1e9;
  for (double x : {3.5, 2.0, 0.0, -3.0}) {  // 1.5, 3, 5 and 8 m from the wall
    ASSERT_TRUE(r.Render({x, 0.0, 0.3}, s, img).ok());
    const double width = RedWidthRad(img, cal);
    const double expect = 2 * std::atan(0.3 / (5.0 - x));
    EXPECT_NEAR(width, expect, 0.012) << "at " << 5.0 - x << " m";
    EXPECT_LT(width, prev);
    prev = width;
    // Ground truth: the picture's centre is where TrueRay says.
    const auto px = cal.Project(TrueRay({x, 0.0, 0.3}, cal.mirror_height_m, 5.0, 0.0, 0.6));
    ASSERT_TRUE(px);
    EXPECT_TRUE(IsRed(img, *px));
  }
}

TEST(OmniRendererTest, DeterministicBytes) {
  auto w = LoadWorld(testing::WorldPath("small.json"));
  ASSERT_TRUE(w.ok()) << w.status().message();
  PeopleSim people(*w);
  SceneState s;
  s.light = "night";
  s.people = people.At(12.5);
  s.noise_seed = 42;
  OmniRenderer a(*w, OmniCalibration{}), b(*w, OmniCalibration{});
  cv::Mat ia, ib, ic;
  ASSERT_TRUE(a.Render({1.0, 1.0, 0.4}, s, ia).ok());
  ASSERT_TRUE(b.Render({1.0, 1.0, 0.4}, s, ib).ok());
  ASSERT_TRUE(a.Render({1.0, 1.0, 0.4}, s, ic).ok());
  EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(ia, ic, cv::NORM_INF), 0.0);
  s.noise_seed = 43;
  ASSERT_TRUE(a.Render({1.0, 1.0, 0.4}, s, ic).ok());
  EXPECT_GT(cv::norm(ia, ic, cv::NORM_INF), 0.0);
  // Night is darker than day away from the lamp.
  SceneState day = s;
  day.light = "day";
  cv::Mat id;
  ASSERT_TRUE(a.Render({1.0, 1.0, 0.4}, day, id).ok());
  EXPECT_GT(cv::mean(id)[1], cv::mean(ic)[1]);
  s.light = "dusk";
  EXPECT_FALSE(a.Render({1.0, 1.0, 0.4}, s, ic).ok());
}

TEST(OmniRendererTest, PeopleOcclude) {
  const World w = PictureRoom();
  OmniCalibration cal;
  OmniRenderer r(w, cal);
  SceneState s;
  cv::Mat img;
  const auto centre = cal.Project(TrueRay({0, 0, 0}, cal.mirror_height_m, 5.0, 0.0, 0.6));
  ASSERT_TRUE(r.Render({0, 0, 0}, s, img).ok());
  EXPECT_TRUE(IsRed(img, *centre));
  s.people = {{{2.5, 0.0}, 1}};  // between the robot and the picture
  ASSERT_TRUE(r.Render({0, 0, 0}, s, img).ok());
  EXPECT_FALSE(IsRed(img, *centre));
}

TEST(PeopleSimTest, DeterministicAndCollisionFree) {
  auto w = LoadWorld(testing::WorldPath("apartment.json"));
  ASSERT_TRUE(w.ok()) << w.status().message();
  PeopleSim a(*w), b(*w);
  ASSERT_EQ(a.count(), 4);
  const Vec2 start{w->start.x_m, w->start.y_m};
  for (const auto& p : a.At(0)) EXPECT_GE(Norm(p.position - start), 1.5);
  bool moved = false;
  std::vector<PersonState> first = a.At(0);
  for (double t = 0; t < 300; t += 0.5) {
    const auto pa = a.At(t), pb = b.At(t);
    for (size_t i = 0; i < pa.size(); ++i) {
      EXPECT_EQ(pa[i].position, pb[i].position);
      EXPECT_GE(w->Clearance(pa[i].position), w->people.radius_m)
          << "person " << i << " at t=" << t;
      moved = moved || Norm(pa[i].position - first[i].position) > 1.0;
    }
  }
  EXPECT_TRUE(moved);
  // Asking for an earlier time again gives the same answer.
  PeopleSim c(*w);
  EXPECT_EQ(c.At(100)[0].position, a.At(100)[0].position);
}

// A walker whose schedule takes it through the robot's place is seen touching the robot, not
// around the cameras; people clear of the robot are left where they are.
TEST(PeopleSimTest, PeopleOverlappingTheRobotAreSeenSteppedAside) {
  const Vec2 robot{2.0, 1.0};
  const std::vector<PersonState> in = {
      {{2.1, 1.0}, 0}, {{2.0, 1.0}, 1}, {{2.0, 0.7}, 2}, {{3.0, 1.0}, 3}, {{2.47, 1.0}, 4}};
  const std::vector<PersonState> out = SteppedAsideFrom(in, robot, 0.25, 0.22);
  ASSERT_EQ(out.size(), in.size());
  for (size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].id, in[i].id);
    EXPECT_GE(Norm(out[i].position - robot), 0.47 - 1e-9) << "person " << i;
  }
  EXPECT_NEAR(out[0].position.x, 2.47, 1e-9);  // radially out, same side
  EXPECT_NEAR(out[0].position.y, 1.0, 1e-9);
  EXPECT_NEAR(out[1].position.x, 2.47, 1e-9);  // on the centre: +x
  EXPECT_NEAR(out[2].position.y, 0.53, 1e-9);
  EXPECT_EQ(out[3].position, in[3].position);  // clear: untouched
  EXPECT_EQ(out[4].position, in[4].position);  // just touching: untouched
}

TEST(StereoRendererTest, DepthMatchesAWallAndIsDeterministic) {
  const World w = PictureRoom();
  StereoOptions o;
  o.tilt_rad = 0.0;
  StereoRenderer r(w, o);
  SceneState s;
  StereoFrame f, g;
  ASSERT_TRUE(r.Render({0, 0, 0}, 0.0, s, f).ok());
  // The optical axis of the left camera hits the east wall: depth = 5 - mount offset.
  const float centre = f.left_depth_m.at<float>(120, 160);
  EXPECT_NEAR(centre, 5.0 - o.mount_forward_m, 0.01);
  // Rows below the horizon see the floor, nearer than the wall.
  EXPECT_LT(f.left_depth_m.at<float>(230, 160), 2.0f);
  ASSERT_TRUE(r.Render({0, 0, 0}, 0.0, s, g).ok());
  EXPECT_EQ(cv::norm(f.left, g.left, cv::NORM_INF), 0.0);
  // Rectified pair: the red picture appears shifted left in the right image by f B / Z.
  auto red_cols = [](const cv::Mat& img) {
    double sum = 0;
    int n = 0;
    for (int u = 0; u < img.cols; ++u) {
      const auto& c = img.at<cv::Vec3b>(120, u);
      if (c[2] > 180 && c[1] < 80) sum += u, ++n;
    }
    return n ? sum / n : -1.0;
  };
  const double disparity = red_cols(f.left) - red_cols(f.right);
  EXPECT_NEAR(disparity, o.intrinsics.fx_px * o.baseline_m / (5.0 - o.mount_forward_m), 1.0);
  // Panning the head by 90 degrees looks at the north wall 3 m away.
  ASSERT_TRUE(r.Render({0, 0, 0}, kPi / 2, s, g).ok());
  EXPECT_NEAR(g.left_depth_m.at<float>(120, 160), 3.0, 0.01);
}

}  // namespace
}  // namespace omninav::sim
