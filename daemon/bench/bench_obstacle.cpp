// `omninav-bench obstacle --world FILE [--frames N] [--scale K] [--steps N] [--out DIR]
//  [--json FILE]`: cost of the obstacle thread's pipeline and of the control thread's step.
//   * stereo frames rendered by the simulator along the world's route (head panned a little left
//     and right), each run through StereoObstacleMapper::Process (SGBM, points, grid): ms per
//     frame p50/p99/max, at the renderer's resolution times --scale;
//   * sm::Step in GENERAL_POSITIONING and OBSTACLE_AVOIDANCE against the last grid: us per step.
//   --out DIR writes obstacle_left.png, obstacle_disparity.png and obstacle_grid.png of one frame.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "daemon/bench/args.h"
#include "daemon/bench/bench_command.h"
#include "drivers/sim/stereo_renderer.h"
#include "drivers/sim/world.h"
#include "nav/obstacle/stereo_obstacles.h"
#include "nav/statemachine/step.h"

namespace omninav::bench {
namespace {

using Clock = std::chrono::steady_clock;

struct Stats {
  double p50 = 0, p99 = 0, max = 0;
};
Stats Summarise(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.p50 = v[v.size() / 2];
  s.p99 = v[std::min(v.size() - 1, v.size() * 99 / 100)];
  s.max = v.back();
  return s;
}

cv::Mat DrawGrid(const obstacle::ObstacleSnapshot& g, const obstacle::Pose2& robot) {
  const int k = 6;  // pixels per cell
  cv::Mat img(obstacle::kSnapshotCells * k, obstacle::kSnapshotCells * k, CV_8UC3,
              cv::Scalar(255, 255, 255));
  for (int iy = 0; iy < obstacle::kSnapshotCells; ++iy)
    for (int ix = 0; ix < obstacle::kSnapshotCells; ++ix)
      if (g.occupied(ix, iy)) {
        const int row = (obstacle::kSnapshotCells - 1 - iy) * k;  // +y up
        cv::rectangle(img, cv::Rect(ix * k, row, k, k), cv::Scalar(40, 40, 200), cv::FILLED);
      }
  const auto to_px = [&](double x, double y) {
    return cv::Point(
        static_cast<int>((x - g.origin_x_m) / g.cell_m * k),
        static_cast<int>((obstacle::kSnapshotCells - (y - g.origin_y_m) / g.cell_m) * k));
  };
  const cv::Point c = to_px(robot.x_m, robot.y_m);
  cv::circle(img, c, static_cast<int>(0.25 / g.cell_m * k), cv::Scalar(200, 120, 0), 2);
  cv::line(img, c,
           to_px(robot.x_m + 0.4 * std::cos(robot.theta_rad),
                 robot.y_m + 0.4 * std::sin(robot.theta_rad)),
           cv::Scalar(200, 120, 0), 2);
  return img;
}

int RunObstacle(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv, {"world", "frames", "scale", "steps", "out", "json"});
  if (!args.ok() || !args->has("world")) {
    std::fprintf(stderr,
                 "obstacle: %s\nusage: omninav-bench obstacle --world FILE [--frames N] "
                 "[--scale K] [--steps N] [--out DIR] [--json FILE]\n",
                 args.ok() ? "--world is required" : args.status().message().c_str());
    return 2;
  }
  auto frames = args->integer("frames", 40);
  auto scale = args->integer("scale", 1);
  auto steps = args->integer("steps", 20000);
  if (!frames.ok() || !scale.ok() || !steps.ok() || *frames < 1 || *scale < 1 || *scale > 4 ||
      *steps < 1) {
    std::fprintf(stderr, "obstacle: --frames/--steps must be >= 1, --scale in 1..4\n");
    return 2;
  }
  auto world = sim::LoadWorld(args->str("world"));
  if (!world.ok()) {
    std::fprintf(stderr, "obstacle: %s\n", world.status().ToString().c_str());
    return 1;
  }
  sim::StereoOptions opt;
  const int k = static_cast<int>(*scale);
  opt.intrinsics.width_px *= k;
  opt.intrinsics.height_px *= k;
  opt.intrinsics.fx_px *= k;
  opt.intrinsics.fy_px *= k;
  opt.intrinsics.cx_px = (opt.intrinsics.cx_px + 0.5) * k - 0.5;
  opt.intrinsics.cy_px = (opt.intrinsics.cy_px + 0.5) * k - 0.5;
  sim::StereoRenderer renderer(*world, opt);

  obstacle::StereoCalibration calib;
  calib.fx_px = opt.intrinsics.fx_px;
  calib.fy_px = opt.intrinsics.fy_px;
  calib.cx_px = opt.intrinsics.cx_px;
  calib.cy_px = opt.intrinsics.cy_px;
  calib.width_px = opt.intrinsics.width_px;
  calib.height_px = opt.intrinsics.height_px;
  calib.baseline_m = opt.baseline_m;
  obstacle::StereoHeadMount mount;
  mount.pan_axis_x_m = opt.mount_forward_m;
  mount.tilt_axis_height_m = opt.height_m;
  mount.camera_left_m = opt.baseline_m / 2;
  obstacle::StereoObstacleParams params;
  params.point_stride_px = k;  // the same point density at every resolution
  obstacle::StereoObstacleMapper mapper(calib, mount, params);

  // Poses along the route (or the start pose), facing the next route point.
  std::vector<sim::Pose2D> poses;
  const auto& route = world->route;
  for (long i = 0; i < *frames; ++i) {
    sim::Pose2D p = world->start;
    if (route.size() >= 2) {
      const double t = static_cast<double>(i) / static_cast<double>(*frames) *
                       static_cast<double>(route.size() - 1);
      const size_t a = std::min(route.size() - 2, static_cast<size_t>(t));
      const double f = t - static_cast<double>(a);
      p.x_m = route[a].x + f * (route[a + 1].x - route[a].x);
      p.y_m = route[a].y + f * (route[a + 1].y - route[a].y);
      p.heading_rad = std::atan2(route[a + 1].y - route[a].y, route[a + 1].x - route[a].x);
    }
    poses.push_back(p);
  }
  std::vector<double> frame_ms;
  sim::StereoFrame frame;
  obstacle::Pose2 last_odom;
  size_t points = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    const double pan = 0.3 * std::sin(0.5 * static_cast<double>(i));
    if (Status s = renderer.Render(poses[i], pan, sim::SceneState{}, frame); !s.ok()) {
      std::fprintf(stderr, "obstacle: render: %s\n", s.ToString().c_str());
      return 1;
    }
    last_odom = {poses[i].x_m, poses[i].y_m, poses[i].heading_rad};
    const auto t0 = Clock::now();
    const Status s = mapper.Process(frame.left, frame.right, {pan, opt.tilt_rad}, last_odom,
                                    FromSeconds(0.1 * static_cast<double>(i)));
    frame_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    if (!s.ok()) {
      std::fprintf(stderr, "obstacle: process: %s\n", s.ToString().c_str());
      return 1;
    }
    points += mapper.last_point_count();
  }
  const Stats fs = Summarise(frame_ms);
  const obstacle::ObstacleSnapshot snap = mapper.Snapshot();
  std::printf(
      "stereo %dx%d, %ld frames: SGBM+points+grid p50 %.1f ms, p99 %.1f ms, max %.1f ms; "
      "%.0f points/frame; last grid %u occupied cells\n",
      calib.width_px, calib.height_px, *frames, fs.p50, fs.p99, fs.max,
      static_cast<double>(points) / static_cast<double>(poses.size()), snap.occupied_count);

  // The control thread's step against that grid, in the two obstacle-aware phases.
  nlohmann::json phases = nlohmann::json::object();
  for (const sm::Phase phase : {sm::Phase::kGeneralPositioning, sm::Phase::kObstacleAvoidance}) {
    sm::Params p;
    sm::State s;
    s.mode = sm::Mode::kNavigating;
    s.phase = phase;
    s.avoid_side = 1;
    s.started = true;
    s.map_pose_known = true;
    s.route.num_legs = 1;
    s.route.legs[0].to_node = 1;
    s.route.legs[0].target = {last_odom.x_m + 3 * std::cos(last_odom.theta_rad),
                              last_odom.y_m + 3 * std::sin(last_odom.theta_rad), 0};
    sm::Inputs in;
    in.odom.valid = in.motor.valid = in.motor.operational = true;
    in.odom.pose = last_odom;
    in.obstacles = snap;
    std::vector<double> us;
    us.reserve(static_cast<size_t>(*steps));
    Timestamp now = FromSeconds(10);
    for (long i = 0; i < *steps; ++i) {
      now += FromSeconds(0.02);
      in.odom.stamp = in.motor.stamp = in.obstacles.stamp = now;
      s.mode = sm::Mode::kNavigating;  // measure the same phase throughout
      s.phase = phase;
      s.phase_elapsed_s = 0;
      s.avoid_elapsed_s = 0;
      const auto t0 = Clock::now();
      const sm::StepOutput out = sm::Step(s, in, now, p);
      us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
      s = out.state;
    }
    const Stats st = Summarise(us);
    std::printf("sm::Step in %s: p50 %.1f us, p99 %.1f us, max %.1f us (%ld steps)\n",
                sm::PhaseName(phase), st.p50, st.p99, st.max, *steps);
    phases[sm::PhaseName(phase)] = {{"p50_us", st.p50}, {"p99_us", st.p99}, {"max_us", st.max}};
  }

  if (args->has("out")) {
    const std::filesystem::path dir = args->str("out");
    std::filesystem::create_directories(dir);
    cv::Mat disp8;
    mapper.disparity().convertTo(disp8, CV_8U, 255.0 / params.disparity.num_disparities_px);
    cv::applyColorMap(disp8, disp8, cv::COLORMAP_JET);
    const bool ok = cv::imwrite((dir / "obstacle_left.png").string(), frame.left) &&
                    cv::imwrite((dir / "obstacle_disparity.png").string(), disp8) &&
                    cv::imwrite((dir / "obstacle_grid.png").string(), DrawGrid(snap, last_odom));
    if (!ok) {
      std::fprintf(stderr, "obstacle: cannot write pictures to %s\n", dir.c_str());
      return 1;
    }
    std::printf("wrote %s/obstacle_{left,disparity,grid}.png\n", dir.c_str());
  }
  if (args->has("json")) {
    nlohmann::json j = {{"width_px", calib.width_px},
                        {"height_px", calib.height_px},
                        {"frames", *frames},
                        {"frame_ms", {{"p50", fs.p50}, {"p99", fs.p99}, {"max", fs.max}}},
                        {"step", phases}};
    std::ofstream f(args->str("json"));
    f << j.dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "obstacle: cannot write %s\n", args->str("json").c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace
OMNINAV_BENCH_COMMAND(obstacle, "stereo obstacle pipeline and state-machine step cost",
                      RunObstacle);
}  // namespace omninav::bench
