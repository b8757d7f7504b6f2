// omninav-bench daemon: omninavd's own figures.
//
//   omninav-bench daemon [--seconds S] [--rate HZ] [--realtime] [--sim-seconds S]
//                        [--latency-seconds S] [--json FILE]
//
// 1. Control-loop period jitter: the daemon's ControlLoop (the same class omninavd runs) on the
//    monotonic clock at --rate Hz for --seconds, while a vision-like load (OpenCV SIFT on a
//    640x480 image, in a loop) runs on another thread. Reports the wake-up lateness behind the
//    absolute deadline and the period, p50 / p99 / max, in microseconds. --realtime asks for
//    SCHED_FIFO (degraded and said so if refused).
// 2. omninavd in simulation: starts the real omninavd with etc/omninav-sim.toml in a temp dir,
//    drives it in a square with the CLI protocol for --sim-seconds wall seconds, stops it with
//    SIGTERM and reports its CPU use (user+system / wall), peak RSS and simulated seconds per
//    wall second.
// 3. Frame timestamp -> wheel command on the bus (robot mode's threads, no hardware): the omni
//    camera rendered on CLOCK_MONOTONIC at 10 Hz (SimFrameSource, stamped at the end of the
//    exposure; the render stands in for the camera's readout), a vision thread (the daemon's
//    PanoramaFeatures + Observe against a stored view), a 100 Hz control thread on absolute
//    deadlines that turns each new observation into a wheel command, RobotDrive's CAN thread
//    (the real CiA 402 master) and two simulated drives on an in-process bus in real time. Each
//    frame's command gets a distinct wheel speed, so the RPDO1 that carries it is recognised on
//    the bus; latency = RPDO1 send time - frame stamp, p50/p99/max, with the stages: frame ->
//    observation published, -> command handed to the CAN thread, -> RPDO1 (waits for SYNC).
//    The state machine's step is replaced by the speed mapping (its cost is in figure 1).
#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>
#include <vector>

#include "daemon/bench/args.h"
#include "daemon/bench/bench_command.h"
#include "daemon/cli/client.h"
#include "daemon/config/config.h"
#include "daemon/runtime/control_loop.h"
#include "daemon/runtime/realtime_sim_drives.h"
#include "daemon/runtime/robot_drive.h"
#include "daemon/services/observation.h"
#include "daemon/services/panorama_features.h"
#include "drivers/base/clock.h"
#include "drivers/can/in_process_bus.h"
#include "drivers/motor/cia402.h"
#include "drivers/sim/sim_frame_source.h"
#include "drivers/sim/world.h"

namespace omninav::bench {
namespace {

using nlohmann::json;

struct Pct {
  double p50 = 0, p99 = 0, max = 0;
};
Pct Percentiles(std::vector<float> v) {
  Pct p;
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    return static_cast<double>(v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))]);
  };
  p.p50 = at(0.50);
  p.p99 = at(0.99);
  p.max = static_cast<double>(v.back());
  return p;
}

std::string SelfDir() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return ".";
  std::string s(buf, static_cast<size_t>(n));
  return s.substr(0, s.rfind('/'));
}

json RunJitter(double seconds, double rate_hz, bool realtime) {
  // The vision-like load: SIFT on a real picture, as fast as it goes, on its own thread.
  std::atomic<bool> stop_load{false};
  std::atomic<uint64_t> extractions{0};
  cv::Mat img =
      cv::imread("/usr/share/doc/opencv-doc/examples/data/graf1.png", cv::IMREAD_GRAYSCALE);
  if (img.empty()) img = cv::Mat(480, 640, CV_8UC1, cv::Scalar(128));
  cv::resize(img, img, cv::Size(640, 480));
  std::thread load([&] {
    auto sift = cv::SIFT::create();
    std::vector<cv::KeyPoint> kp;
    cv::Mat desc;
    while (!stop_load.load()) {
      sift->detectAndCompute(img, cv::noArray(), kp, desc);
      extractions.fetch_add(1);
    }
  });

  MonotonicClock clock;
  CommandQueue commands(16);
  ReplyQueue replies(16);
  ControlLoop::Options o;
  o.rate_hz = rate_hz;
  o.timing_samples = static_cast<size_t>(seconds * rate_hz) + 16;
  ControlLoop loop(clock, o, {}, commands, replies, nullptr);
  std::string rt = "off";
  std::thread control([&] {
    if (realtime) {
      sched_param sp{};
      sp.sched_priority = 50;
      rt = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0 ? "on" : "refused";
    }
    loop.Run();
  });
  const Timestamp end = clock.now() + FromSeconds(seconds);
  clock.sleep_until(end);
  loop.RequestStop();
  control.join();
  stop_load.store(true);
  load.join();
  const Pct late = Percentiles(loop.lateness_us());
  const Pct period = Percentiles(loop.period_us());
  std::printf("control loop %.0f Hz for %.0f s (SCHED_FIFO %s), SIFT load %.1f extractions/s:\n",
              rate_hz, seconds, rt.c_str(), static_cast<double>(extractions.load()) / seconds);
  std::printf("  lateness behind deadline  p50 %8.1f us  p99 %8.1f us  max %8.1f us\n", late.p50,
              late.p99, late.max);
  std::printf("  period (nominal %.0f us)  p50 %8.1f us  p99 %8.1f us  max %8.1f us\n",
              1e6 / rate_hz, period.p50, period.p99, period.max);
  return {{"rate_hz", rate_hz},
          {"seconds", seconds},
          {"sched_fifo", rt},
          {"load_sift_per_s", static_cast<double>(extractions.load()) / seconds},
          {"cycles", loop.cycles()},
          {"lateness_us", {{"p50", late.p50}, {"p99", late.p99}, {"max", late.max}}},
          {"period_us", {{"p50", period.p50}, {"p99", period.p99}, {"max", period.max}}}};
}

json RunSim(double wall_seconds) {
  const std::string bin = SelfDir();
  char tmpl[] = "/tmp/omninav-bench-XXXXXX";
  if (!::mkdtemp(tmpl)) return {{"error", "mkdtemp"}};
  const std::string dir = tmpl;
  const std::string sock = dir + "/s.sock";
  std::string config = bin + "/../etc/omninav/omninav-sim.toml";
  if (const char* src = std::getenv("OMNINAV_SOURCE_DIR"))
    config = std::string(src) + "/etc/omninav-sim.toml";
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 2);
    const std::string daemon = bin + "/omninavd";
    const std::string db = dir + "/map.db";
    ::execl(daemon.c_str(), daemon.c_str(), "--config", config.c_str(), "--socket", sock.c_str(),
            "--db", db.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  MonotonicClock clock;
  const Timestamp start = clock.now();
  Result<Client> c = Status(ENOENT, "");
  for (int i = 0; i < 500 && !c.ok(); ++i) {
    c = Client::Connect(sock);
    if (!c.ok()) std::this_thread::sleep_for(std::chrono::milliseconds(20));  // daemon start-up
  }
  json result;
  double sim_t0 = -1, sim_t1 = 0;
  if (c.ok()) {
    const Timestamp end = start + FromSeconds(wall_seconds);
    int leg = 0;
    while (clock.now() < end) {
      auto s = c->Call("status");
      if (!s.ok() || !(*s)["ok"].get<bool>()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        continue;
      }
      const double t = (*s)["result"]["time_s"];
      if (sim_t0 < 0) sim_t0 = t;
      sim_t1 = t;
      // A square: 2 s straight, 2 s turning (simulated time), over and over.
      (void)c->Call(
          "drive",
          {{"v_mps", leg % 2 ? 0.0 : 0.3}, {"w_radps", leg % 2 ? 0.78 : 0.0}, {"duration_s", 2.0}});
      ++leg;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));  // pacing the CLI, not sync
    }
  }
  const double wall = ToSeconds(clock.now() - start);
  ::kill(pid, SIGTERM);
  int status = 0;
  rusage ru{};
  ::wait4(pid, &status, 0, &ru);
  const double cpu = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                     1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  std::string rm = "rm -rf '" + dir + "'";
  if (std::system(rm.c_str()) != 0) std::fprintf(stderr, "could not remove %s\n", dir.c_str());
  const double sim_s = sim_t0 >= 0 ? sim_t1 - sim_t0 : 0;
  std::printf("omninavd in simulation (%s), %.1f s wall:\n", config.c_str(), wall);
  std::printf("  CPU %.1f%% of one core, peak RSS %.1f MiB, %.1f simulated s per wall s, exit %d\n",
              100.0 * cpu / wall, static_cast<double>(ru.ru_maxrss) / 1024.0, sim_s / wall,
              WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  return {{"wall_s", wall},
          {"cpu_percent", 100.0 * cpu / wall},
          {"peak_rss_mib", static_cast<double>(ru.ru_maxrss) / 1024.0},
          {"sim_s_per_wall_s", sim_s / wall},
          {"exit_code", WIFEXITED(status) ? WEXITSTATUS(status) : -1}};
}

std::string SourcePath(const std::string& rel) {
  if (const char* src = std::getenv("OMNINAV_SOURCE_DIR")) return std::string(src) + "/" + rel;
  return SelfDir() + "/../../" + rel;  // build/bin -> the source tree
}

json Stats(const char* what, const std::vector<float>& ms) {
  const Pct p = Percentiles(ms);
  std::printf("  %-44s p50 %7.2f ms  p99 %7.2f ms  max %7.2f ms\n", what, p.p50, p.p99, p.max);
  return {{"p50_ms", p.p50}, {"p99_ms", p.p99}, {"max_ms", p.max}};
}

json RunLatency(double seconds, bool realtime) {
  using std::chrono::milliseconds;
  auto config = LoadConfig(SourcePath("etc/omninav-sim.toml"));
  if (!config) return {{"error", config.status().message()}};
  auto world = sim::LoadWorld(SourcePath("etc/worlds/small.json"));
  if (!world) return {{"error", world.status().message()}};
  MonotonicClock clock;

  // The bus, with a tap recording every RPDO1 to the left drive (node 1): when, and its target.
  can::InProcessCanNetwork net(clock);
  std::mutex tap_mu;
  std::vector<std::pair<Timestamp, int32_t>> rpdos;
  rpdos.reserve(static_cast<size_t>(seconds * 200) + 64);
  net.set_tap([&](const can::CanFrameEvent& ev, const std::string&) {
    if (ev.frame.can_id != motor::cob::kRpdo1 + 1 || ev.frame.len < 6) return;
    int32_t v = 0;
    std::memcpy(&v, ev.frame.data + 2, 4);  // little-endian on x86, as CANopen
    std::lock_guard lock(tap_mu);
    rpdos.emplace_back(ev.timestamp, v);
  });
  motor::DiffDriveOptions mo;
  mo.geometry.wheel_radius_m = config->can.wheel_radius_m;
  mo.geometry.track_m = config->can.track_width_m;
  mo.geometry.counts_per_rev = static_cast<int32_t>(config->can.counts_per_rev);
  mo.drive_consumer_timeout_ms = 3000;  // a loaded machine must not fault the drives
  mo.drive_heartbeat_timeout = milliseconds(2000);
  mo.odometry_timeout = milliseconds(500);
  mo.sdo_timeout = milliseconds(500);
  RealtimeSimDrives drives(net, clock);
  RobotDriveOptions ro;
  ro.realtime = realtime;
  auto drive =
      RobotDrive::Create(net.connect("master", motor::DiffDriveMaster::Filters(mo)), mo, clock, ro);
  if (!drive) return {{"error", drive.status().message()}};
  RobotDrive& d = **drive;

  // Each frame's command: one of 8 forward speeds, 0.02 m/s apart, in turn.
  auto speed_of = [](uint64_t seq) { return 0.05 + 0.02 * static_cast<double>(seq % 8); };
  auto class_of_counts = [&](int32_t counts) {
    const double v = counts * 2.0 * 3.14159265358979323846 / mo.geometry.counts_per_rev *
                     mo.geometry.wheel_radius_m;
    return static_cast<int>(std::lround((v - 0.05) / 0.02));
  };

  const Duration period = FromSeconds(0.01);
  Timestamp next = clock.now();
  for (int i = 0; i < 1000 && !d.motor().operational; ++i) {  // bring-up, at most 10 s
    d.Command(0, 0, clock.now());
    next += period;
    clock.sleep_until(next);
  }
  if (!d.motor().operational) return {{"error", "drives not operational"}};

  // The vision thread: render (exposure end = stamp), features, match against the start view.
  struct Seen {
    uint64_t seq;
    Timestamp stamp, published;
    int positive;
  };
  Latest<Seen> seen;
  std::atomic<bool> stop_vision{false};
  std::atomic<int> vision_errors{0};
  const Timestamp t0 = clock.now();
  std::thread vision([&] {
    auto features = services::PanoramaFeatures::Create(config->camera.omni);
    if (!features) {
      vision_errors.store(1);
      return;
    }
    auto scene = [&](Timestamp t, sim::Pose2D& pose, sim::SceneState& sc) {
      pose = world->start;
      pose.x_m += 0.1 * std::sin(ToSeconds(t - t0));  // a little motion: real matching work
      sc.light = "day";
      return omninav::Status::Ok();
    };
    sim::SimFrameSource cam(*world, config->camera.omni, {}, clock, milliseconds(100), scene);
    if (!cam.start().ok()) return;
    Frame f;
    if (!cam.next(f, std::chrono::seconds(1)).ok()) return;
    auto ref = features->Extract(f.image);
    if (!ref) return;
    while (!stop_vision.load()) {
      if (!cam.next(f, milliseconds(200)).ok()) continue;
      auto cur = features->Extract(f.image);
      if (!cur) {
        vision_errors.fetch_add(1);
        continue;
      }
      const services::Observation o = services::Observe(*cur, *ref);
      seen.write(Seen{f.sequence, f.stamp, clock.now(), o.positive});
    }
  });

  // The control thread (this one): 100 Hz; a new observation becomes a new wheel command.
  struct Sample {
    Timestamp stamp, published, commanded;
    int cls;
  };
  std::vector<Sample> samples;
  samples.reserve(static_cast<size_t>(seconds * 20) + 16);
  uint64_t last_seq = ~uint64_t{0};
  double v = 0;
  const Timestamp end = clock.now() + FromSeconds(seconds);
  next = clock.now();
  while (clock.now() < end) {
    next += period;
    clock.sleep_until(next);
    const Timestamp now = clock.now();
    if (auto s = seen.read(); s && s->seq != last_seq) {
      last_seq = s->seq;
      v = speed_of(s->seq);
      samples.push_back({s->stamp, s->published, now, static_cast<int>(s->seq % 8)});
    }
    d.Command(v, 0, now);
  }
  stop_vision.store(true);
  vision.join();
  d.Shutdown(clock.now());

  std::vector<float> total, to_vision, to_command, to_bus;
  {
    std::lock_guard lock(tap_mu);
    size_t j = 0;
    for (const Sample& s : samples) {
      while (j < rpdos.size() && rpdos[j].first < s.commanded) ++j;
      size_t k = j;
      while (k < rpdos.size() && class_of_counts(rpdos[k].second) != s.cls) ++k;
      if (k == rpdos.size()) break;  // the run ended before it went out
      total.push_back(static_cast<float>(ToMillis(rpdos[k].first - s.stamp)));
      to_vision.push_back(static_cast<float>(ToMillis(s.published - s.stamp)));
      to_command.push_back(static_cast<float>(ToMillis(s.commanded - s.published)));
      to_bus.push_back(static_cast<float>(ToMillis(rpdos[k].first - s.commanded)));
    }
  }
  std::printf(
      "frame timestamp -> wheel command on the bus (%zu frames in %.0f s, CAN thread "
      "SCHED_FIFO %s):\n",
      total.size(), seconds, realtime ? "asked" : "off");
  json j = {
      {"frames", total.size()}, {"seconds", seconds}, {"vision_errors", vision_errors.load()}};
  j["frame_to_rpdo"] = Stats("frame stamp -> RPDO1 on the bus", total);
  j["frame_to_observation"] = Stats("  frame stamp -> observation published", to_vision);
  j["observation_to_command"] = Stats("  observation -> command (control 100 Hz)", to_command);
  j["command_to_rpdo"] = Stats("  command -> RPDO1 (next SYNC, 10 ms)", to_bus);
  return j;
}

int Main(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv, {"seconds", "rate", "sim-seconds", "latency-seconds", "json"},
                          {"realtime"});
  if (!args) {
    std::fprintf(stderr, "omninav-bench daemon: %s\n", args.status().message().c_str());
    return 2;
  }
  auto seconds = args->num("seconds", 10.0);
  auto rate = args->num("rate", 100.0);
  auto sim_seconds = args->num("sim-seconds", 10.0);
  auto latency_seconds = args->num("latency-seconds", 20.0);
  if (!seconds || !rate || !sim_seconds || !latency_seconds || *rate <= 0) {
    std::fprintf(stderr, "omninav-bench daemon: bad number\n");
    return 2;
  }
  json out;
  out["control_loop"] = RunJitter(*seconds, *rate, args->has("realtime"));
  if (*sim_seconds > 0) out["simulation"] = RunSim(*sim_seconds);
  if (*latency_seconds > 0)
    out["frame_to_bus"] = RunLatency(*latency_seconds, args->has("realtime"));
  if (args->has("json")) std::ofstream(args->str("json")) << out.dump(2) << "\n";
  return 0;
}

}  // namespace

OMNINAV_BENCH_COMMAND(daemon,
                      "control-loop jitter under vision load; omninavd CPU/memory in simulation; "
                      "frame timestamp -> wheel command on the bus",
                      Main);

}  // namespace omninav::bench
