// `omninav-bench render --world FILE --pose X,Y,TH [--light NAME] [--people N] [--seed S]
//  [--time T] --out DIR`: writes what the simulated robot sees at a pose, for a person to look at:
//   omni_raw.png    the raw catadioptric image (default OmniCalibration)
//   panorama.png    a simple unwrap of it (bearing +pi at the left to -pi at the right)
//   stereo_left.png, stereo_right.png, stereo_depth.png   the stereo pair and its true depth
//   floor_plan.png  walls, boxes, lamps, route, the robot and the people
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "daemon/bench/args.h"
#include "daemon/bench/bench_command.h"
#include "drivers/camera/omni_calibration.h"
#include "drivers/sim/floor_plan.h"
#include "drivers/sim/omni_renderer.h"
#include "drivers/sim/people.h"
#include "drivers/sim/stereo_renderer.h"
#include "drivers/sim/world.h"

namespace omninav::bench {
namespace {

// Picture-only unwrap through OmniCalibration::Project (the production unwrap is nav/vision's).
cv::Mat Unwrap(const cv::Mat& raw, const OmniCalibration& c, int width, int height) {
  cv::Mat map_x(height, width, CV_32F), map_y(height, width, CV_32F);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double bearing = sim::kPi - (x + 0.5) * 2 * sim::kPi / width;
      const double elev =
          c.max_elevation_rad - (y + 0.5) * (c.max_elevation_rad - c.min_elevation_rad) / height;
      const auto p = c.Project({bearing, elev});
      map_x.at<float>(y, x) = p ? static_cast<float>(p->u) : -1.f;
      map_y.at<float>(y, x) = p ? static_cast<float>(p->v) : -1.f;
    }
  cv::Mat out;
  cv::remap(raw, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return out;
}

bool Write(const std::filesystem::path& p, const cv::Mat& img) {
  if (!cv::imwrite(p.string(), img)) {
    std::fprintf(stderr, "render: cannot write %s\n", p.c_str());
    return false;
  }
  std::printf("wrote %s (%dx%d)\n", p.c_str(), img.cols, img.rows);
  return true;
}

int RunRender(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv, {"world", "pose", "light", "people", "seed", "time", "out", "pan"});
  if (!args.ok()) {
    std::fprintf(stderr, "render: %s\n", args.status().message().c_str());
    return 2;
  }
  if (!args->has("world") || !args->has("out")) {
    std::fprintf(
        stderr,
        "usage: omninav-bench render --world FILE --pose X,Y,TH [--light NAME] [--people N] "
        "[--seed S] [--time T_S] [--pan RAD] --out DIR\n");
    return 2;
  }
  auto world = sim::LoadWorld(args->str("world"));
  if (!world.ok()) {
    std::fprintf(stderr, "render: %s\n", world.status().message().c_str());
    return 1;
  }
  const sim::Pose2D start = world->start;
  auto pose_v = args->list("pose", 3, {start.x_m, start.y_m, start.heading_rad});
  auto people_n = args->integer("people", world->people.count);
  auto seed = args->integer("seed", 1);
  auto time_s = args->num("time", 0.0);
  auto pan = args->num("pan", 0.0);
  for (const Status* s :
       {pose_v.ok() ? nullptr : &pose_v.status(), people_n.ok() ? nullptr : &people_n.status(),
        seed.ok() ? nullptr : &seed.status(), time_s.ok() ? nullptr : &time_s.status(),
        pan.ok() ? nullptr : &pan.status()})
    if (s) {
      std::fprintf(stderr, "render: %s\n", s->message().c_str());
      return 2;
    }
  const sim::Pose2D pose{(*pose_v)[0], (*pose_v)[1], (*pose_v)[2]};
  if (world->Clearance({pose.x_m, pose.y_m}) < 0.05) {
    std::fprintf(stderr, "render: pose %.2f,%.2f is inside a wall or box of %s\n", pose.x_m,
                 pose.y_m, world->name.c_str());
    return 1;
  }
  sim::PeopleSim people(*world, static_cast<int>(*people_n), static_cast<uint64_t>(*seed));
  sim::SceneState scene;
  scene.light = args->str("light", "day");
  scene.people = people.At(*time_s);
  scene.noise_seed = static_cast<uint64_t>(*seed);

  const std::filesystem::path out = args->str("out");
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    std::fprintf(stderr, "render: cannot create %s: %s\n", out.c_str(), ec.message().c_str());
    return 1;
  }

  OmniCalibration calib;
  sim::OmniRenderer omni(*world, calib);
  cv::Mat raw;
  const auto t0 = std::chrono::steady_clock::now();
  if (Status s = omni.Render(pose, scene, raw); !s.ok()) {
    std::fprintf(stderr, "render: %s\n", s.message().c_str());
    return 1;
  }
  const auto t1 = std::chrono::steady_clock::now();
  std::printf("omni render: %.2f ms (one frame, cold)\n",
              std::chrono::duration<double, std::milli>(t1 - t0).count());
  bool ok = Write(out / "omni_raw.png", raw);
  ok = ok && Write(out / "panorama.png", Unwrap(raw, calib, 1440, 360));

  sim::StereoRenderer stereo(*world, sim::StereoOptions{});
  sim::StereoFrame sf;
  if (Status s = stereo.Render(pose, *pan, scene, sf); !s.ok()) {
    std::fprintf(stderr, "render: %s\n", s.message().c_str());
    return 1;
  }
  cv::Mat depth8;
  sf.left_depth_m.convertTo(depth8, CV_8U, 255.0 / 6.0);  // 0-6 m
  cv::Mat depth_color;
  cv::applyColorMap(depth8, depth_color, cv::COLORMAP_JET);
  ok = ok && Write(out / "stereo_left.png", sf.left) && Write(out / "stereo_right.png", sf.right) &&
       Write(out / "stereo_depth.png", depth_color);

  sim::FloorPlanOptions fo;
  fo.light = scene.light;
  ok = ok && Write(out / "floor_plan.png", sim::DrawFloorPlan(*world, fo, pose, scene.people));
  return ok ? 0 : 1;
}

}  // namespace
OMNINAV_BENCH_COMMAND(render, "render the simulated cameras and a floor plan at a pose", RunRender);
}  // namespace omninav::bench
