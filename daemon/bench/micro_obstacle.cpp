// Micro-benchmark of the stereo obstacle grid: one rendered frame of the apartment (true depth
// as the roam's SGBM-like disparity) folded into the grid, points and grid update together
// (StereoObstacleMapper::ProcessDisparity), at the simulator's stereo resolution.
// Run: omninav-bench micro --benchmark_filter='Grid'
// The world is etc/worlds/apartment.json found from OMNINAV_SOURCE_DIR or the current directory.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "daemon/services/sim_stereo_mount.h"
#include "drivers/sim/stereo_renderer.h"
#include "drivers/sim/world.h"
#include "nav/obstacle/stereo_obstacles.h"

namespace omninav::bench {
namespace {

void BM_GridProcessDisparity(benchmark::State& state) {
  const char* src = std::getenv("OMNINAV_SOURCE_DIR");
  auto w = sim::LoadWorld(std::string(src ? src : ".") + "/etc/worlds/apartment.json");
  if (!w.ok()) return state.SkipWithError("apartment.json not found (set OMNINAV_SOURCE_DIR)");
  sim::StereoRenderer renderer(*w);
  sim::StereoFrame frame;
  sim::SceneState scene;
  scene.light = "day";
  if (!renderer.Render(w->start, 0.0, scene, frame).ok())
    return state.SkipWithError("render failed");
  const sim::StereoOptions& so = renderer.options();
  obstacle::StereoObstacleParams params;
  obstacle::StereoObstacleMapper mapper(services::SimStereoCalibration(so),
                                        services::SimStereoMount(so), params);
  cv::Mat disparity;
  services::SimDisparityAsSgbm(frame.left_depth_m, so.intrinsics.fx_px * so.baseline_m,
                               params.disparity, disparity);
  const obstacle::Pose2 odom{w->start.x_m, w->start.y_m, w->start.heading_rad};
  double t_s = 1.0;
  for (auto _ : state) {
    t_s += 0.25;
    if (!mapper.ProcessDisparity(disparity, {0.0, so.tilt_rad}, odom, FromSeconds(t_s)).ok())
      return state.SkipWithError("ProcessDisparity failed");
  }
  state.counters["occupied_cells"] = mapper.Snapshot().occupied_count;
}
BENCHMARK(BM_GridProcessDisparity)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace omninav::bench
