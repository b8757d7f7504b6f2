#include "daemon/bench/homing_fig6.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>

#include "drivers/sim/rng.h"
#include "nav/vision/angles.h"

namespace omninav::bench {
namespace {

constexpr double kW = 6.0, kH = 4.0;  // room, centred on the origin
constexpr int kFeatures = 160;

// A point at arc length s along the walls (counter-clockwise from the south-west corner).
std::pair<double, double> OnWalls(double s) {
  const double p = 2 * (kW + kH);
  s = std::fmod(std::fmod(s, p) + p, p);
  if (s < kW) return {-kW / 2 + s, -kH / 2};
  if ((s -= kW) < kH) return {kW / 2, -kH / 2 + s};
  if ((s -= kH) < kW) return {kW / 2 - s, kH / 2};
  s -= kW;
  return {-kW / 2, kH / 2 - s};
}

Fig6Run Simulate(const std::string& name, std::vector<std::pair<double, double>> lms,
                 const ScaleHomingOptions& homing, const DriveLawOptions& drive) {
  Fig6Run run;
  run.name = name;
  run.landmarks = std::move(lms);
  const double gx = 1.2, gy = 0.6;  // goal
  double x = -1.8, y = -1.2, th = 0.0;
  run.straight_m = std::hypot(gx - x, gy - y);
  constexpr double kDt = 0.05, kMaxT = 120.0, kSize = 10.0;
  double prev_omega = 0;
  int steps = 0;
  run.path.push_back({x, y});
  for (double t = 0; t < kMaxT; t += kDt) {
    if (std::hypot(gx - x, gy - y) < 0.05) {
      run.reached = true;
      break;
    }
    std::vector<Correspondence> pairs;
    for (const auto& [lx, ly] : run.landmarks) {
      Correspondence c;
      c.bearing_rad = WrapPi(std::atan2(ly - y, lx - x) - th);
      c.scale = kSize / std::hypot(lx - x, ly - y);
      c.ref_bearing_rad = std::atan2(ly - gy, lx - gx);
      c.ref_scale = kSize / std::hypot(lx - gx, ly - gy);
      pairs.push_back(c);
    }
    auto h = ScaleHoming(pairs, homing);
    if (!h.ok()) break;
    // Normalise by the count so the speed does not depend on how many features there are.
    const double n = static_cast<double>(pairs.size());
    auto cmd = DriveLaw(4.0 * h->vx / n, 4.0 * h->vy / n, drive);
    if (!cmd.ok()) break;
    const double nx = x + cmd->v_mps * std::cos(th) * kDt;
    const double ny = y + cmd->v_mps * std::sin(th) * kDt;
    run.path_length_m += std::hypot(nx - x, ny - y);
    x = nx;
    y = ny;
    th = WrapPi(th + cmd->omega_radps * kDt);
    run.total_turn_rad += std::abs(cmd->omega_radps) * kDt;
    if (steps++ > 0) run.mean_abs_domega += std::abs(cmd->omega_radps - prev_omega) / kDt;
    prev_omega = cmd->omega_radps;
    run.time_s = t + kDt;
    run.path.push_back({x, y});
  }
  if (steps > 1) run.mean_abs_domega /= (steps - 1);
  run.final_error_m = std::hypot(gx - x, gy - y);
  return run;
}

}  // namespace

std::vector<Fig6Run> RunFig6(const ScaleHomingOptions& homing, const DriveLawOptions& drive,
                             uint64_t seed) {
  sim::Rng rng{seed};
  const double perimeter = 2 * (kW + kH);
  std::vector<std::pair<double, double>> iso, one;
  for (int i = 0; i < kFeatures; ++i) iso.push_back(OnWalls(perimeter * rng.uniform()));
  // One-sided: 90% on the east wall (arc length kW .. kW + kH), the rest anywhere.
  for (int i = 0; i < kFeatures; ++i)
    one.push_back(i < kFeatures * 9 / 10 ? OnWalls(kW + kH * rng.uniform())
                                         : OnWalls(perimeter * rng.uniform()));
  return {Simulate("isotropic", iso, homing, drive), Simulate("one-sided", one, homing, drive)};
}

cv::Mat DrawFig6(const std::vector<Fig6Run>& runs) {
  const double k = 80, m = 0.4;
  const int w = static_cast<int>((kW + 2 * m) * k), h = static_cast<int>((kH + 2 * m) * k);
  cv::Mat img(h + 60, w * static_cast<int>(runs.size()), CV_8UC3, cv::Scalar(250, 250, 250));
  for (size_t i = 0; i < runs.size(); ++i) {
    const int ox = static_cast<int>(i) * w;
    auto px = [&](double x, double y) {
      return cv::Point(ox + static_cast<int>((x + kW / 2 + m) * k),
                       static_cast<int>((kH / 2 + m - y) * k));
    };
    cv::rectangle(img, px(-kW / 2, kH / 2), px(kW / 2, -kH / 2), cv::Scalar(40, 40, 40), 2);
    for (const auto& [x, y] : runs[i].landmarks)
      cv::circle(img, px(x, y), 3, cv::Scalar(30, 90, 200), cv::FILLED, cv::LINE_AA);
    for (size_t j = 1; j < runs[i].path.size(); ++j)
      cv::line(img, px(runs[i].path[j - 1].first, runs[i].path[j - 1].second),
               px(runs[i].path[j].first, runs[i].path[j].second), cv::Scalar(60, 150, 30), 2,
               cv::LINE_AA);
    cv::circle(img, px(-1.8, -1.2), 6, cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
    cv::drawMarker(img, px(1.2, 0.6), cv::Scalar(200, 60, 20), cv::MARKER_STAR, 16, 2);
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s: path %.2f m (straight %.2f), %s, |dw/dt| %.2f rad/s2",
                  runs[i].name.c_str(), runs[i].path_length_m, runs[i].straight_m,
                  runs[i].reached ? "reached" : "NOT reached", runs[i].mean_abs_domega);
    cv::putText(img, buf, cv::Point(ox + 6, h + 20), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
    std::snprintf(buf, sizeof buf, "160 features, Eq. 1 + Eq. 4, time %.1f s, turned %.2f rad",
                  runs[i].time_s, runs[i].total_turn_rad);
    cv::putText(img, buf, cv::Point(ox + 6, h + 40), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
  }
  return img;
}

}  // namespace omninav::bench
