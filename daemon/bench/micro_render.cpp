// Micro-benchmarks of the simulator: omnidirectional render, stereo render, plant step.
// Run: omninav-bench micro --benchmark_filter='Sim'
// The world is etc/worlds/apartment.json found from OMNINAV_SOURCE_DIR or the current directory.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "drivers/sim/omni_renderer.h"
#include "drivers/sim/people.h"
#include "drivers/sim/robot_plant.h"
#include "drivers/sim/stereo_renderer.h"
#include "drivers/sim/world.h"

namespace omninav::bench {
namespace {

const sim::World* Apartment() {
  static std::unique_ptr<sim::World> world = [] {
    const char* src = std::getenv("OMNINAV_SOURCE_DIR");
    const std::string path = std::string(src ? src : ".") + "/etc/worlds/apartment.json";
    auto w = sim::LoadWorld(path);
    if (!w.ok()) {
      std::fprintf(stderr, "micro_render: %s (set OMNINAV_SOURCE_DIR)\n",
                   w.status().message().c_str());
      return std::unique_ptr<sim::World>();
    }
    return std::make_unique<sim::World>(std::move(w).value());
  }();
  return world.get();
}

sim::SceneState Scene(const sim::World& w, const char* light) {
  sim::PeopleSim people(w);
  sim::SceneState s;
  s.light = light;
  s.people = people.At(30.0);
  return s;
}

void BM_SimOmniRender(benchmark::State& state, const char* light) {
  const sim::World* w = Apartment();
  if (!w) return state.SkipWithError("apartment.json not found");
  sim::OmniRenderer r(*w, OmniCalibration{});
  sim::SceneState s = Scene(*w, light);
  cv::Mat img;
  uint64_t seed = 0;
  for (auto _ : state) {
    s.noise_seed = ++seed;
    if (!r.Render(w->start, s, img).ok()) return state.SkipWithError("render failed");
    benchmark::DoNotOptimize(img.data);
  }
}
BENCHMARK_CAPTURE(BM_SimOmniRender, day, "day")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SimOmniRender, night, "night")->Unit(benchmark::kMillisecond);

void BM_SimStereoRender(benchmark::State& state) {
  const sim::World* w = Apartment();
  if (!w) return state.SkipWithError("apartment.json not found");
  sim::StereoRenderer r(*w);
  sim::SceneState s = Scene(*w, "day");
  sim::StereoFrame f;
  for (auto _ : state) {
    if (!r.Render(w->start, 0.0, s, f).ok()) return state.SkipWithError("render failed");
    benchmark::DoNotOptimize(f.left.data);
  }
}
BENCHMARK(BM_SimStereoRender)->Unit(benchmark::kMillisecond);

void BM_SimPlantStep(benchmark::State& state) {
  const sim::World* w = Apartment();
  if (!w) return state.SkipWithError("apartment.json not found");
  sim::RobotPlant p(*w, sim::PlantOptions{}, w->start);
  p.SetPeople(Scene(*w, "day").people);
  double sign = 1;
  for (auto _ : state) {
    // Turn in place back and forth so the robot never leaves its free spot.
    p.SetWheelVelocity(sim::Wheel::kLeft, sign * 2.0);
    p.SetWheelVelocity(sim::Wheel::kRight, -sign * 2.0);
    p.Step();
    sign = p.pose().heading_rad > 1.0 ? 1 : (p.pose().heading_rad < -1.0 ? -1 : sign);
  }
}
BENCHMARK(BM_SimPlantStep);

}  // namespace
}  // namespace omninav::bench
