// omninav-simcam: the simulated omnidirectional camera as a real V4L2 device — renders the world
// (drivers/sim OmniRenderer, the calibration of an omninavd config) and writes the frames into a
// v4l2loopback OUTPUT node, so omninavd in robot mode captures them with V4l2Camera (HIL VM).
//
//   omninav-simcam --world FILE --device /dev/video10 [--config omninavd.toml]
//                  [--pose X,Y,HEADING_DEG] [--fps 10] [--frames N] [--light day] [-v]
//
// The robot stands still at --pose (default: the world's start pose), so the view is rendered
// once and the same image is written at --fps (the emulated VM could not render at frame rate).
// SIGTERM/SIGINT end it; SIGSTOP/SIGCONT make "the camera gone" for a fault test.
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "daemon/bench/args.h"
#include "daemon/config/config.h"
#include "drivers/base/clock.h"
#include "drivers/base/log.h"
#include "drivers/camera/v4l2_output.h"
#include "drivers/sim/omni_renderer.h"
#include "drivers/sim/world.h"

namespace {

using namespace omninav;  // NOLINT

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) {
  g_stop = 1;
}

struct Flags {
  std::string world, device = "/dev/video10", config, light = "day";
  bool have_pose = false;
  double x_m = 0, y_m = 0, heading_deg = 0;
  double fps = 10.0;
  long frames = 0;  // 0: until signalled
  bool verbose = false;
};

constexpr const char* kUsage =
    "usage: omninav-simcam --world FILE --device /dev/videoN [--config omninavd.toml] "
    "[--pose X,Y,HEADING_DEG] [--fps F] [--frames N] [--light NAME] [-v|--verbose]";

[[noreturn]] void Usage(const std::string& why) {
  std::fprintf(stderr, "omninav-simcam: %s\n%s\n", why.c_str(), kUsage);
  std::exit(2);
}

template <typename T>
T Take(Result<T> r) {
  if (!r) Usage(r.status().message());
  return std::move(*r);
}

Flags Parse(int argc, char** argv) {
  auto args = bench::Args::Parse(std::vector<std::string>(argv + 1, argv + argc),
                                 {"world", "device", "config", "light", "pose", "fps", "frames"},
                                 {"verbose"});
  if (!args) Usage(args.status().message());
  Flags f;
  f.world = args->str("world");
  f.device = args->str("device", f.device);
  f.config = args->str("config");
  f.light = args->str("light", f.light);
  f.have_pose = args->has("pose");
  const std::vector<double> pose = Take(args->list("pose", 3, {0, 0, 0}));
  f.x_m = pose[0];
  f.y_m = pose[1];
  f.heading_deg = pose[2];
  f.fps = Take(args->num("fps", f.fps));
  f.frames = Take(args->integer("frames", 0));
  f.verbose = args->has("verbose");
  if (f.world.empty()) Usage("--world is required");
  if (!(f.fps > 0 && f.fps <= 120)) Usage("--fps must be in (0, 120]");
  if (f.frames < 0) Usage("--frames must be >= 0");
  for (const std::string& p : args->positional()) {
    if (p != "-v") Usage("unexpected argument " + p);
    f.verbose = true;
  }
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  const Flags f = Parse(argc, argv);
  SetLogLevel(f.verbose ? LogLevel::kDebug : LogLevel::kInfo);

  // The calibration and image size omninavd will expect: its config, else the defaults.
  Config config;
  if (!f.config.empty()) {
    auto c = LoadConfig(f.config);
    if (!c) {
      std::fprintf(stderr, "omninav-simcam: %s\n", c.status().message().c_str());
      return 2;
    }
    config = std::move(*c);
  }
  auto world = sim::LoadWorld(f.world);
  if (!world) {
    std::fprintf(stderr, "omninav-simcam: %s\n", world.status().message().c_str());
    return 2;
  }
  if (!world->lights.count(f.light)) Usage("--light: the world has no light \"" + f.light + "\"");
  sim::Pose2D pose = world->start;
  if (f.have_pose) pose = {f.x_m, f.y_m, f.heading_deg * 3.14159265358979323846 / 180.0};

  sim::OmniRenderer renderer(*world, config.camera.omni);
  sim::SceneState scene;
  scene.light = f.light;
  cv::Mat image;
  if (Status s = renderer.Render(pose, scene, image); !s.ok()) {
    std::fprintf(stderr, "omninav-simcam: render: %s\n", s.ToString().c_str());
    return 1;
  }

  V4l2OutputOptions oo;
  oo.device = f.device;
  oo.width_px = image.cols;
  oo.height_px = image.rows;
  V4l2Output out(oo);
  if (Status s = out.open(); !s.ok()) {
    std::fprintf(stderr, "omninav-simcam: %s\n", s.ToString().c_str());
    return 1;
  }
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGINT, OnSignal);
  OMNI_INFO("simcam", "%s at (%.2f, %.2f, %.0f deg) -> %s, %dx%d at %.1f fps", world->name.c_str(),
            pose.x_m, pose.y_m, pose.heading_rad * 180.0 / 3.14159265358979323846,
            out.device_path().c_str(), image.cols, image.rows, f.fps);

  // Absolute deadlines: the frame rate does not drift with the write time.
  MonotonicClock clock;
  const Duration period = FromSeconds(1.0 / f.fps);
  Timestamp due = clock.now();
  LogCounter errors;
  while (!g_stop && (f.frames == 0 || static_cast<long>(out.frames_written()) < f.frames)) {
    if (Status s = out.write(image); !s.ok() && errors.first())
      OMNI_WARN("simcam", "write: %s", s.ToString().c_str());
    due += period;
    // After a SIGSTOP the deadlines are far behind: re-anchor instead of a burst of frames.
    if (clock.now() > due + period) due = clock.now();
    clock.sleep_until(due);
  }
  OMNI_INFO("simcam", "%llu frames written", static_cast<unsigned long long>(out.frames_written()));
  return 0;
}
