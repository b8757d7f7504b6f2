// omninav-bench daemon: omninavd's own figures.
//
//   omninav-bench daemon [--seconds S] [--rate HZ] [--realtime] [--sim-seconds S] [--json FILE]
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
#include "daemon/runtime/control_loop.h"
#include "drivers/base/clock.h"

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

int Main(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv, {"seconds", "rate", "sim-seconds", "json"}, {"realtime"});
  if (!args) {
    std::fprintf(stderr, "omninav-bench daemon: %s\n", args.status().message().c_str());
    return 2;
  }
  auto seconds = args->num("seconds", 10.0);
  auto rate = args->num("rate", 100.0);
  auto sim_seconds = args->num("sim-seconds", 10.0);
  if (!seconds || !rate || !sim_seconds || *rate <= 0) {
    std::fprintf(stderr, "omninav-bench daemon: bad number\n");
    return 2;
  }
  json out;
  out["control_loop"] = RunJitter(*seconds, *rate, args->has("realtime"));
  if (*sim_seconds > 0) out["simulation"] = RunSim(*sim_seconds);
  if (args->has("json")) std::ofstream(args->str("json")) << out.dump(2) << "\n";
  return 0;
}

}  // namespace

OMNINAV_BENCH_COMMAND(daemon,
                      "control-loop jitter under vision load; omninavd CPU/memory in simulation",
                      Main);

}  // namespace omninav::bench
