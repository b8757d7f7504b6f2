// OmniRenderer: the raw image of an upward-looking catadioptric camera on the simulated robot — a
// ring on a dark frame, laid out by OmniCalibration (the same struct the vision code unwraps
// with), with lighting, exposure and seeded sensor noise.
//
// How: the calibration is inverted once per pixel (bearing column, tan(elevation), angular
// footprint). Per frame one horizontal ray per bearing column is cast through the walls, boxes and
// people (SceneCaster), then each ring pixel walks its column's hits to find what its elevation
// meets: floor, a side, a box top or the ceiling. Textures are mip-mapped and the level follows the
// pixel's footprint, so a picture seen from twice as far is drawn half as big and equally sharp
// (SIFT scale follows distance). Same world, pose, scene (light, people, noise seed) and options ->
// identical bytes.
//
// Thread-safety: Render() mutates per-frame buffers; one renderer per thread. The World must
// outlive the renderer.
#pragma once

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <vector>

#include "drivers/base/status.h"
#include "drivers/camera/omni_calibration.h"
#include "drivers/sim/pose2d.h"
#include "drivers/sim/scene.h"
#include "drivers/sim/world.h"

namespace omninav::sim {

struct OmniRenderOptions {
  int bearing_columns = 1440;    // horizontal rays per frame (0.25 deg at the default)
  double noise_stddev_dn = 2.0;  // Gaussian sensor noise, digital numbers (0-255)
  double exposure = 1.0;         // multiplies every pixel before saturation
  int frame_dn = 8;              // the dark frame outside the ring
  int hub_dn = 35;               // the camera's own reflection inside the inner radius
};

class OmniRenderer {
 public:
  OmniRenderer(const World& world, OmniCalibration calibration, OmniRenderOptions options = {});

  // Fills `out_bgr` (CV_8UC3, calibration size; reallocated only when needed).
  // EINVAL for an invalid calibration or an unknown light name.
  Status Render(const Pose2D& pose, const SceneState& scene, cv::Mat& out_bgr);

  const OmniCalibration& calibration() const { return calib_; }
  const World& world() const { return world_; }

 private:
  struct RingPixel {
    int32_t offset;   // byte offset of the pixel in the image
    uint16_t column;  // bearing column
    float tan_elevation;
    float log2_angle;  // log2 of the pixel's angular footprint (rad)
  };
  void Precompute();

  const World& world_;
  OmniCalibration calib_;
  OmniRenderOptions opt_;
  Status calib_status_;
  SceneCaster caster_;
  std::vector<RingPixel> ring_;
  std::vector<uint8_t> background_;  // BGR of the whole frame outside the ring
  std::vector<ColumnHits> columns_;
  std::vector<Vec2> column_dir_;
  std::vector<int8_t> noise_;  // unit-stddev Gaussian table, scaled by 16
};

// Ground truth for tests and vision: the ray (robot-frame bearing, elevation above the mirror's
// horizontal plane) under which a world point (x, y, z) is seen from `pose` by a mirror at
// `mirror_height_m`.
OmniRay TrueRay(const Pose2D& pose, double mirror_height_m, double x_m, double y_m, double z_m);

}  // namespace omninav::sim
