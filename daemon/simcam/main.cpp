// omninav-simcam: the simulated cameras as real V4L2 devices — renders the world (drivers/sim
// OmniRenderer with the calibration of an omninavd config, and/or the StereoRenderer pair of its
// [stereo] section) and writes the frames into v4l2loopback OUTPUT nodes, so omninavd in robot
// mode captures them with V4l2Camera (HIL VM).
//
//   omninav-simcam --world FILE [--device /dev/video10] [--left DEV --right DEV]
//                  [--config omninavd.toml] [--pose X,Y,HEADING_DEG] [--fps 10] [--frames N]
//                  [--light day] [-v]
//
// The robot stands still at --pose (default: the world's start pose), so the view is rendered
// once and the same image is written at --fps (the emulated VM could not render at frame rate).
// SIGTERM/SIGINT end it; SIGSTOP/SIGCONT make "the camera gone" for a fault test.
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "daemon/bench/args.h"
#include "daemon/config/config.h"
#include "daemon/runtime/robot_stereo.h"
#include "drivers/base/clock.h"
#include "drivers/base/log.h"
#include "drivers/camera/v4l2_output.h"
#include "drivers/sim/omni_renderer.h"
#include "drivers/sim/stereo_renderer.h"
#include "drivers/sim/world.h"

namespace {

using namespace omninav;  // NOLINT

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) {
  g_stop = 1;
}

struct Flags {
  std::string world, device, left, right, config, light = "day";
  bool have_pose = false;
  double x_m = 0, y_m = 0, heading_deg = 0;
  double fps = 10.0;
  long frames = 0;  // 0: until signalled
  bool verbose = false;
};

constexpr const char* kUsage =
    "usage: omninav-simcam --world FILE [--device /dev/videoN] [--left DEV --right DEV] "
    "[--config omninavd.toml] "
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
  auto args = bench::Args::Parse(
      std::vector<std::string>(argv + 1, argv + argc),
      {"world", "device", "left", "right", "config", "light", "pose", "fps", "frames"},
      {"verbose"});
  if (!args) Usage(args.status().message());
  Flags f;
  f.world = args->str("world");
  f.device = args->str("device");
  f.left = args->str("left");
  f.right = args->str("right");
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
  if (f.left.empty() != f.right.empty()) Usage("--left and --right go together");
  if (f.device.empty() && f.left.empty()) Usage("nothing to write: --device and/or --left/--right");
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

  // What to write where: the omni view (--device) and/or the stereo pair (--left, --right).
  struct Stream {
    cv::Mat image;
    std::unique_ptr<V4l2Output> out;
  };
  std::vector<Stream> streams;
  sim::SceneState scene;
  scene.light = f.light;
  auto add = [&](const std::string& device, cv::Mat image) {
    V4l2OutputOptions oo;
    oo.device = device;
    oo.width_px = image.cols;
    oo.height_px = image.rows;
    auto out = std::make_unique<V4l2Output>(oo);
    if (Status s = out->open(); !s.ok()) {
      std::fprintf(stderr, "omninav-simcam: %s\n", s.ToString().c_str());
      std::exit(1);
    }
    OMNI_INFO("simcam", "%s at (%.2f, %.2f, %.0f deg) -> %s, %dx%d at %.1f fps",
              world->name.c_str(), pose.x_m, pose.y_m,
              pose.heading_rad * 180.0 / 3.14159265358979323846, out->device_path().c_str(),
              image.cols, image.rows, f.fps);
    streams.push_back({std::move(image), std::move(out)});
  };
  if (!f.device.empty()) {
    sim::OmniRenderer renderer(*world, config.camera.omni);
    cv::Mat image;
    if (Status s = renderer.Render(pose, scene, image); !s.ok()) {
      std::fprintf(stderr, "omninav-simcam: render: %s\n", s.ToString().c_str());
      return 1;
    }
    add(f.device, image);
  }
  if (!f.left.empty()) {
    // The pair of the config's [stereo] section, head at pan 0 (a head that does not move).
    sim::StereoRenderer renderer(*world, SimStereoOptionsFromConfig(config.stereo));
    sim::StereoFrame pair;
    if (Status s = renderer.Render(pose, 0.0, scene, pair); !s.ok()) {
      std::fprintf(stderr, "omninav-simcam: stereo render: %s\n", s.ToString().c_str());
      return 1;
    }
    add(f.left, pair.left);
    add(f.right, pair.right);
  }
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGINT, OnSignal);

  // Absolute deadlines: the frame rate does not drift with the write time. The streams are
  // written back to back, so a stereo pair's two frames get nearly the same driver stamp.
  MonotonicClock clock;
  const Duration period = FromSeconds(1.0 / f.fps);
  Timestamp due = clock.now();
  LogCounter errors;
  long written = 0;
  while (!g_stop && (f.frames == 0 || written < f.frames)) {
    for (Stream& st : streams)
      if (Status s = st.out->write(st.image); !s.ok() && errors.first())
        OMNI_WARN("simcam", "write: %s", s.ToString().c_str());
    ++written;
    due += period;
    // After a SIGSTOP the deadlines are far behind: re-anchor instead of a burst of frames.
    if (clock.now() > due + period) due = clock.now();
    clock.sleep_until(due);
  }
  OMNI_INFO("simcam", "%ld frames written per stream", written);
  return 0;
}
