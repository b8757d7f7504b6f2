// `omninav-bench pipeline [--world FILE] [--frames N] [--threads N] [--json FILE]
//  [vision flags, vision_flags.h]`:
// per-stage latency of the vision step on rendered frames along the world's teaching route:
// unwrap, features (band-limited SIFT), matching (ratio + cross-check), outlier rejection,
// homing (Eq. 1 and Eq. 2), score (Eq. 3). Each frame is matched against the view 0.6 m back
// along the route (a node the robot is homing to). Rendering is not timed. OpenCV runs on
// --threads threads (default 1: "one core").
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <map>

#include "daemon/bench/args.h"
#include "daemon/bench/bench_command.h"
#include "daemon/bench/vision_flags.h"
#include "drivers/sim/omni_renderer.h"
#include "drivers/sim/world.h"
#include "nav/homing/visual_homing.h"

namespace omninav::bench {
namespace {

// Wall time and this thread's CPU time: on a shared, loaded machine the CPU time is what the
// stage costs, the wall time what it took here.
struct Stamp {
  std::chrono::steady_clock::time_point wall;
  double cpu_ms;
};
Stamp Now() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return {std::chrono::steady_clock::now(),
          static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6};
}
double Ms(const Stamp& a, const Stamp& b) {
  return std::chrono::duration<double, std::milli>(b.wall - a.wall).count();
}
double CpuMs(const Stamp& a, const Stamp& b) {
  return b.cpu_ms - a.cpu_ms;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double idx = p * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(idx)), hi = static_cast<size_t>(std::ceil(idx));
  return v[lo] + (v[hi] - v[lo]) * (idx - static_cast<double>(lo));
}

// Poses every `step_m` along the route polyline (or a circle around the start without one).
std::vector<sim::Pose2D> RoutePoses(const sim::World& w, double step_m, int count) {
  std::vector<sim::Vec2> pts = w.route;
  if (pts.size() < 2) {
    for (int i = 0; i <= 16; ++i)
      pts.push_back(
          {w.start.x_m + 0.8 * std::cos(i * M_PI / 8), w.start.y_m + 0.8 * std::sin(i * M_PI / 8)});
  }
  std::vector<sim::Pose2D> out;
  while (static_cast<int>(out.size()) < count) {
    for (size_t i = 1; i < pts.size() && static_cast<int>(out.size()) < count; ++i) {
      const sim::Vec2 a = pts[i - 1], b = pts[i];
      const double len = std::hypot(b.x - a.x, b.y - a.y);
      const double heading = std::atan2(b.y - a.y, b.x - a.x);
      for (double s = 0; s < len && static_cast<int>(out.size()) < count; s += step_m)
        out.push_back({a.x + (b.x - a.x) * s / len, a.y + (b.y - a.y) * s / len, heading});
    }
  }
  return out;
}

int RunPipeline(const std::vector<std::string>& argv) {
  std::set<std::string> value_flags = {"world", "frames", "threads", "json"};
  value_flags.merge(VisionValueFlags());
  auto args = Args::Parse(argv, value_flags);
  auto fail = [](const std::string& m) {
    std::fprintf(stderr, "pipeline: %s\n", m.c_str());
    return 2;
  };
  if (!args.ok()) return fail(args.status().message());
  auto frames = args->integer("frames", 300);
  auto threads = args->integer("threads", 1);
  for (const Status* s :
       {frames.ok() ? nullptr : &frames.status(), threads.ok() ? nullptr : &threads.status()})
    if (s) return fail(s->message());
  VisualHomingOptions o;
  const std::string world_path = args->str("world", "etc/worlds/apartment.json");
  auto world = sim::LoadWorld(world_path);
  if (!world.ok()) return fail(world.status().message());
  if (Status s = ApplyVisionFlags(*args, o); !s.ok()) return fail(s.message());
  cv::setNumThreads(static_cast<int>(std::clamp(*threads, 1L, 16L)));

  const OmniCalibration calib;
  auto vh_scale = VisualHoming::Create(calib, o);
  if (!vh_scale.ok()) return fail(vh_scale.status().message());
  VisualHomingOptions oi = o;
  oi.method = HomingMethod::kIbvs;
  auto vh_ibvs = VisualHoming::Create(calib, oi);
  if (!vh_ibvs.ok()) return fail(vh_ibvs.status().message());
  sim::OmniRenderer renderer(*world, calib);

  const int n = static_cast<int>(std::clamp(*frames, 2L, 100000L));
  constexpr double kStepM = 0.15;
  constexpr int kGoalLag = 4;  // goal node 0.6 m back along the route
  const auto poses = RoutePoses(*world, kStepM, n + kGoalLag);
  std::map<std::string, std::vector<double>> ms, cpu;
  std::vector<double> total, total_cpu, features_n, positive_n;
  std::vector<FeatureSet> history;
  cv::Mat raw, pano;
  for (int i = 0; i < n + kGoalLag; ++i) {
    sim::SceneState scene;
    scene.noise_seed = static_cast<uint64_t>(i);
    if (Status s = renderer.Render(poses[static_cast<size_t>(i)], scene, raw); !s.ok())
      return fail(s.message());
    const Stamp t0 = Now();
    if (Status s = vh_scale->Unwrap(raw, pano); !s.ok()) return fail(s.message());
    const Stamp t1 = Now();
    auto f = vh_scale->Extract(pano);
    if (!f.ok()) return fail(f.status().message());
    const Stamp t2 = Now();
    history.push_back(std::move(*f));
    if (i < kGoalLag) continue;
    const FeatureSet& cur = history.back();
    const FeatureSet& goal = history[history.size() - 1 - kGoalLag];
    auto m = MatchFeatures(cur, goal, o.matching);
    if (!m.ok()) return fail(m.status().message());
    const Stamp t3 = Now();
    const RejectionResult rej = RejectOutliers(cur, goal, *m, o.rejection);
    const Stamp t4 = Now();
    const auto pairs = MakeCorrespondences(cur, goal, rej.inliers);
    auto hs = ScaleHoming(pairs, o.scale);
    const Stamp t5 = Now();
    auto hi = IbvsHoming(pairs, o.ibvs, rej.rotation_rad);
    const Stamp t6 = Now();
    std::vector<double> bearings;
    bearings.reserve(pairs.size());
    for (const Correspondence& c : pairs) bearings.push_back(c.bearing_rad);
    const WaypointScore sc = ScoreWaypoint(bearings, o.score);
    const Stamp t7 = Now();
    (void)hs;
    (void)hi;
    (void)sc;
    const std::pair<const char*, std::pair<const Stamp*, const Stamp*>> stages[] = {
        {"unwrap", {&t0, &t1}},    {"features", {&t1, &t2}},     {"matching", {&t2, &t3}},
        {"rejection", {&t3, &t4}}, {"homing_scale", {&t4, &t5}}, {"homing_ibvs", {&t5, &t6}},
        {"score", {&t6, &t7}}};
    for (const auto& [name, ab] : stages) {
      ms[name].push_back(Ms(*ab.first, *ab.second));
      cpu[name].push_back(CpuMs(*ab.first, *ab.second));
    }
    // The vision step: unwrap + features + match + reject + one homing (the slower, IBVS) + score.
    total.push_back(Ms(t0, t4) + Ms(t5, t7));
    total_cpu.push_back(CpuMs(t0, t4) + CpuMs(t5, t7));
    features_n.push_back(static_cast<double>(cur.size()));
    positive_n.push_back(static_cast<double>(rej.inliers.size()));
  }
  nlohmann::json j = {
      {"world", world_path},
      {"panorama_width", o.panorama.width_px},
      {"panorama_height", o.panorama.height_px},
      {"frames", static_cast<int>(total.size())},
      {"opencv_threads", cv::getNumThreads()},
      {"octave_layers", o.features.octave_layers},
      {"contrast_threshold", o.features.contrast_threshold},
      {"detection_scale", o.features.detection_scale},
      {"band_rad", {o.features.band_min_elevation_rad, o.features.band_max_elevation_rad}},
      {"vision", DescribeVision(o)},
      {"total_ms_p50", Percentile(total, 0.5)},
      {"total_ms_p99", Percentile(total, 0.99)},
      {"total_cpu_ms_p50", Percentile(total_cpu, 0.5)},
      {"total_cpu_ms_p99", Percentile(total_cpu, 0.99)},
      {"features_p50", Percentile(features_n, 0.5)},
      {"positive_matches_p50", Percentile(positive_n, 0.5)}};
  std::printf(
      "pipeline: %s, %dx%d panorama, %zu frames, %d OpenCV thread(s), layers %d, "
      "contrast %.3f, detection scale %.2f, band [%.2f, %.2f] rad\n",
      world_path.c_str(), o.panorama.width_px, o.panorama.height_px, total.size(),
      cv::getNumThreads(), o.features.octave_layers, o.features.contrast_threshold,
      o.features.detection_scale, o.features.band_min_elevation_rad,
      o.features.band_max_elevation_rad);
  std::printf("  vision: %s\n", DescribeVision(o).c_str());
  for (const auto& [name, v] : ms) {
    const auto& c = cpu[name];
    j["stages"][name] = {{"p50", Percentile(v, 0.5)},
                         {"p99", Percentile(v, 0.99)},
                         {"cpu_p50", Percentile(c, 0.5)},
                         {"cpu_p99", Percentile(c, 0.99)}};
    std::printf("  %-13s wall p50 %7.2f p99 %7.2f ms   cpu p50 %7.2f p99 %7.2f ms\n", name.c_str(),
                Percentile(v, 0.5), Percentile(v, 0.99), Percentile(c, 0.5), Percentile(c, 0.99));
  }
  std::printf(
      "  %-13s wall p50 %7.2f p99 %7.2f ms   cpu p50 %7.2f p99 %7.2f ms   "
      "(features/frame %.0f, positive matches %.0f)\n",
      "vision step", Percentile(total, 0.5), Percentile(total, 0.99), Percentile(total_cpu, 0.5),
      Percentile(total_cpu, 0.99), Percentile(features_n, 0.5), Percentile(positive_n, 0.5));
  if (args->has("json")) {
    std::ofstream f(args->str("json"));
    f << j.dump(1) << "\n";
    if (!f) return fail("cannot write " + args->str("json"));
  }
  return 0;
}

}  // namespace
OMNINAV_BENCH_COMMAND(pipeline, "per-stage latency of the vision step (p50/p99)", RunPipeline);
}  // namespace omninav::bench
