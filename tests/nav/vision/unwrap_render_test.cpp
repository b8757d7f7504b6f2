// The unwrap against the renderer's ground truth: a dark pillar rendered at a known world position
// lands in the panorama column that the bearing convention predicts for its true bearing
// (sim::TrueRay), whatever the robot's pose and heading. This ties three conventions together
// that the other tests check one at a time: the renderer's camera, the calibration's mirror model
// and the panorama's column -> bearing map.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "drivers/sim/omni_renderer.h"
#include "drivers/sim/world.h"
#include "nav/vision/angles.h"
#include "nav/vision/panorama.h"

namespace omninav {
namespace {

// An 8 x 8 m room with plain light walls, a plain floor and ceiling, and one 0.16 m square dark
// pillar reaching the ceiling at (px, py).
std::string PillarWorld(double px, double py) {
  char box[256];
  std::snprintf(box, sizeof box,
                R"({"center": [%.3f, %.3f], "size": [0.16, 0.16], "height": 2.5,
                    "texture": {"procedural": "plain", "color": [15, 15, 15]}})",
                px, py);
  const std::string wall_tex = R"("base": {"procedural": "plain", "color": [225, 225, 225]})";
  auto wall = [&](const char* from, const char* to) {
    return std::string(R"({"from": )") + from + R"(, "to": )" + to + ", " + wall_tex + "}";
  };
  return std::string(R"({"name": "pillar", "wall_height": 2.5,
    "floor": {"texture": {"procedural": "plain", "color": [200, 200, 200]}},
    "ceiling": {"texture": {"procedural": "plain", "color": [235, 235, 235]}},
    "walls": [)") +
         wall("[0, 0]", "[8, 0]") + "," + wall("[8, 0]", "[8, 8]") + "," +
         wall("[8, 8]", "[0, 8]") + "," + wall("[0, 8]", "[0, 0]") + R"(],
    "boxes": [)" +
         box + R"(],
    "lights": {"day": {"gain": 1.0, "tint": [1.0, 1.0, 1.0]}},
    "start": [4.0, 4.0, 0.0]})";
}

// Bearing of the pillar found in the panorama row at elevation 0: the circular centroid of the
// columns darker than half the row's median.
double FoundBearing(const cv::Mat& pano, const PanoramaGeometry& g) {
  const int row = static_cast<int>(std::lround(g.RowForElevation(0.0)));
  const uchar* p = pano.ptr<uchar>(row);
  double sx = 0, sy = 0;
  int dark = 0;
  for (int x = 0; x < pano.cols; ++x) {
    if (p[x] > 80) continue;
    const double b = g.BearingForColumn(x);
    sx += std::cos(b);
    sy += std::sin(b);
    ++dark;
  }
  EXPECT_GT(dark, 2) << "pillar not found";
  EXPECT_LT(dark, 60) << "more than the pillar is dark";
  return std::atan2(sy, sx);
}

struct Case {
  double px, py;     // pillar
  sim::Pose2D pose;  // robot
  PanoramaOptions panorama;
};

TEST(UnwrapRenderTest, APillarLandsAtTheColumnOfItsTrueBearing) {
  PanoramaOptions vardy;  // default: column 0 = nose, clockwise
  PanoramaOptions ccw;
  ccw.bearing_direction = 1;
  ccw.bearing_offset_rad = 1.0;
  ccw.width_px = 1024;
  const Case cases[] = {
      {6.0, 4.0, {4.0, 4.0, 0.0}, vardy},   // dead ahead: bearing 0, column 0
      {4.0, 6.5, {4.0, 4.0, 0.0}, vardy},   // on the left: +90 deg
      {2.0, 2.5, {4.0, 4.0, 0.0}, vardy},   // behind, right
      {6.0, 6.0, {3.5, 4.5, 2.2}, vardy},   // turned robot
      {1.5, 5.0, {4.5, 3.0, -1.0}, vardy},  // turned the other way
      {6.0, 2.0, {3.0, 3.0, 0.7}, ccw},     // another convention and width
  };
  const OmniCalibration calib;
  for (const Case& c : cases) {
    auto world = sim::ParseWorld(PillarWorld(c.px, c.py), "pillar.json");
    ASSERT_TRUE(world.ok()) << world.status().message();
    sim::OmniRenderer renderer(*world, calib);
    cv::Mat raw;
    sim::SceneState scene;
    ASSERT_TRUE(renderer.Render(c.pose, scene, raw).ok());
    auto u = Unwrapper::Create(calib, c.panorama);
    ASSERT_TRUE(u.ok()) << u.status().message();
    cv::Mat pano;
    ASSERT_TRUE(u->Unwrap(raw, pano).ok());
    const OmniRay truth =
        sim::TrueRay(c.pose, calib.mirror_height_m, c.px, c.py, calib.mirror_height_m);
    EXPECT_NEAR(truth.elevation_rad, 0.0, 1e-9);
    const double found = FoundBearing(pano, u->geometry());
    EXPECT_NEAR(WrapPi(found - truth.bearing_rad), 0.0, RadFromDeg(1.0))
        << "pillar (" << c.px << ", " << c.py << ") true bearing " << DegFromRad(truth.bearing_rad)
        << " deg, found " << DegFromRad(found);
    // And the column the convention predicts holds the dark pillar.
    const PanoramaGeometry& g = u->geometry();
    const int col =
        static_cast<int>(std::lround(g.ColumnForBearing(truth.bearing_rad))) % g.width_px;
    const int row = static_cast<int>(std::lround(g.RowForElevation(0.0)));
    EXPECT_LT(pano.at<uchar>(row, col), 80) << "column " << col;
  }
}

}  // namespace
}  // namespace omninav
