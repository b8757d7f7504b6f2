// `omninav-bench capture`: capture latency, from the driver's timestamp of a frame to the moment
// the consumer holds it (V4l2Camera::next() returned, the copy into Frame::image done), plus
// frame drops. Needs a real V4L2 device, so it runs in the HIL VM (tests/hil) or on a robot.
//
//   omninav-bench capture --device /dev/video9 --feed            # v4l2loopback, fed by a thread
//   omninav-bench capture --device /dev/video0 --format raw      # vivid (nominal stamps!)
//
// With --feed a writer thread writes frames at --rate-hz into the (loopback) device; the driver
// stamps each at write(), so the figure is kernel wake-up + poll + DQBUF + (libv4l2 conversion) +
// copy. vivid stamps the *nominal* end of each frame, which can be ahead of the clock when its
// thread runs late: its figures are reported but say little.
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon/bench/args.h"
#include "daemon/bench/bench_command.h"
#include "drivers/camera/v4l2_camera.h"
#include "drivers/camera/v4l2_output.h"

namespace omninav::bench {
namespace {

Timestamp MonoNow() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return Timestamp{static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec};
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<size_t>(std::min<double>(static_cast<double>(v.size() - 1),
                                                      p * static_cast<double>(v.size() - 1) + 0.5));
  return v[i];
}

cv::Mat FeedFrame(int w, int h, uint32_t fourcc, uint32_t i) {
  cv::Mat bgr(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      bgr.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uint8_t>((x + static_cast<int>(i) * 9) & 0xff),
                    static_cast<uint8_t>(y & 0xff), static_cast<uint8_t>((x ^ y) & 0xff));
  if (fourcc != kFourCCYuyv) return bgr;
  cv::Mat yuyv(h, w, CV_8UC2);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      yuyv.at<cv::Vec2b>(y, x) = {static_cast<uint8_t>(bgr.at<cv::Vec3b>(y, x)[1]), 128};
  return yuyv;
}

int RunCapture(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv,
                          {"device", "frames", "width", "height", "format", "raw-format", "rate-hz",
                           "feed-format", "json"},
                          {"feed"});
  if (!args) {
    std::fprintf(stderr, "capture: %s\n", args.status().message().c_str());
    return 2;
  }
  V4l2CameraOptions o;
  o.device = args->str("device", "/dev/video9");
  const auto frames = args->integer("frames", 300);
  const auto width = args->integer("width", 640);
  const auto height = args->integer("height", 480);
  const auto rate = args->num("rate-hz", 30);
  if (!frames || !width || !height || !rate || *frames < 2 || *rate <= 0) {
    std::fprintf(stderr, "capture: --frames >= 2, --width, --height and --rate-hz > 0 needed\n");
    return 2;
  }
  o.width_px = static_cast<int>(*width);
  o.height_px = static_cast<int>(*height);
  const std::string format = args->str("format", "bgr24");
  if (format == "bgr24")
    o.output = PixelOutput::kBgr24;
  else if (format == "rgb24")
    o.output = PixelOutput::kRgb24;
  else if (format == "raw")
    o.output = PixelOutput::kRaw;
  else {
    std::fprintf(stderr, "capture: --format must be bgr24, rgb24 or raw\n");
    return 2;
  }
  if (args->has("raw-format")) {
    auto f = ParseFourCC(args->str("raw-format"));
    if (!f) {
      std::fprintf(stderr, "capture: %s\n", f.status().message().c_str());
      return 2;
    }
    o.raw_preference = {*f};
  }

  // The feeder: one frame before the camera opens (v4l2loopback needs a format), then a
  // fixed-rate stream on absolute deadlines until the capture is done.
  const bool feed = args->has("feed");
  uint32_t feed_fourcc = kFourCCBgr24;
  if (args->has("feed-format")) {
    auto f = ParseFourCC(args->str("feed-format"));
    if (!f || (*f != kFourCCBgr24 && *f != kFourCCYuyv)) {
      std::fprintf(stderr, "capture: --feed-format must be bgr24 or yuyv\n");
      return 2;
    }
    feed_fourcc = *f;
  }
  V4l2Output out({o.device, o.width_px, o.height_px, feed_fourcc});
  std::vector<cv::Mat> feed_frames;
  std::atomic<bool> stop{false};
  std::atomic<uint64_t> write_errors{0};
  std::thread feeder;
  if (feed) {
    if (Status st = out.open(); !st.ok()) {
      std::fprintf(stderr, "capture: %s\n", st.ToString().c_str());
      return 1;
    }
    for (uint32_t i = 0; i < 8; ++i)
      feed_frames.push_back(FeedFrame(o.width_px, o.height_px, feed_fourcc, i));
    if (Status st = out.write(feed_frames[0]); !st.ok()) {
      std::fprintf(stderr, "capture: %s\n", st.ToString().c_str());
      return 1;
    }
  }
  V4l2Camera cam(o);
  if (Status st = cam.start(); !st.ok()) {
    std::fprintf(stderr, "capture: %s\n", st.ToString().c_str());
    return 1;
  }
  if (feed) {
    feeder = std::thread([&] {
      const Duration period = FromSeconds(1.0 / *rate);
      Timestamp next = MonoNow();
      for (uint32_t i = 1; !stop.load(std::memory_order_relaxed); ++i) {
        next += period;
        timespec ts{static_cast<time_t>(next.count() / 1000000000LL),
                    static_cast<long>(next.count() % 1000000000LL)};
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
        }
        if (!out.write(feed_frames[i % feed_frames.size()]).ok()) ++write_errors;
      }
    });
  }

  Frame f;
  std::vector<double> latency_ms;
  int errors = 0;
  Timestamp first{0}, last{0};
  // The first frame may have waited in the ring since before start(): not a latency sample.
  for (long i = 0; i <= *frames && errors < 5; ++i) {
    const Status st = cam.next(f, std::chrono::seconds(3));
    const Timestamp now = MonoNow();
    if (!st.ok()) {
      std::fprintf(stderr, "capture: %s\n", st.ToString().c_str());
      ++errors;
      continue;
    }
    if (i == 0) continue;
    latency_ms.push_back(ToMillis(now - f.stamp));
    if (first == Timestamp{0}) first = now;
    last = now;
  }
  stop = true;
  if (feeder.joinable()) feeder.join();
  const CaptureStats& s = cam.stats();
  const double seconds = ToSeconds(last - first);
  nlohmann::json j = {
      {"device", cam.device_path()},
      {"driver", cam.device_info().driver},
      {"format", FourCCToString(cam.format().fourcc)},
      {"source_format", FourCCToString(cam.format().source_fourcc)},
      {"converted", cam.format().converted},
      {"width_px", cam.width_px()},
      {"height_px", cam.height_px()},
      {"buffers", cam.buffer_count()},
      {"fed_at_hz", feed ? *rate : 0.0},
      {"frames", latency_ms.size()},
      {"fps", seconds > 0 ? static_cast<double>(latency_ms.size() - 1) / seconds : 0.0},
      {"latency_ms",
       {{"p50", Percentile(latency_ms, 0.5)},
        {"p90", Percentile(latency_ms, 0.9)},
        {"p99", Percentile(latency_ms, 0.99)},
        {"max", latency_ms.empty() ? 0.0 : *std::max_element(latency_ms.begin(), latency_ms.end())},
        {"min",
         latency_ms.empty() ? 0.0 : *std::min_element(latency_ms.begin(), latency_ms.end())}}},
      {"dropped", s.dropped},
      {"driver_stamps", s.driver_stamps},
      {"dequeue_stamps", s.dequeue_stamps},
      {"errors", errors},
      {"write_errors", write_errors.load()},
  };
  std::printf("%s\n", j.dump(2).c_str());
  if (args->has("json")) {
    std::ofstream file(args->str("json"));
    file << j.dump(2) << "\n";
    if (!file) {
      std::fprintf(stderr, "capture: cannot write %s\n", args->str("json").c_str());
      return 1;
    }
  }
  return errors == 0 && !latency_ms.empty() ? 0 : 1;
}

}  // namespace
OMNINAV_BENCH_COMMAND(capture,
                      "V4L2 capture latency, driver stamp -> consumer (--device, --feed for "
                      "v4l2loopback, --format bgr24|raw, --frames, --json FILE)",
                      RunCapture);
}  // namespace omninav::bench
