#include "daemon/bench/homing_plots.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

#include "drivers/sim/floor_plan.h"
#include "nav/vision/angles.h"

namespace omninav::bench {
namespace {

// Green (0 deg) -> yellow (45) -> red (>= 90 deg).
cv::Scalar AeColour(double ae_rad) {
  const double t = std::clamp(DegFromRad(ae_rad) / 90.0, 0.0, 1.0);
  return t < 0.5 ? cv::Scalar(0, 200, 510 * t) : cv::Scalar(0, 200 * (1 - t) * 2, 255);
}

void Title(cv::Mat& img, const std::string& s) {
  cv::putText(img, s, {6, 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(20, 20, 20), 1,
              cv::LINE_AA);
}

}  // namespace

cv::Mat DrawField(const sim::World* world, const GridSpec& grid, const FieldResult& result,
                  const std::string& title) {
  const double k = 90.0;  // px per metre
  // Bounds of the grid in the world, with a margin.
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (int r : {0, grid.rows - 1})
    for (int c : {0, grid.cols - 1}) {
      double x, y;
      grid.CellPosition(c, r, x, y);
      x0 = std::min(x0, x);
      x1 = std::max(x1, x);
      y0 = std::min(y0, y);
      y1 = std::max(y1, y);
    }
  const double margin = 0.8;
  cv::Mat img;
  double lo_x, hi_y;
  if (world) {
    sim::FloorPlanOptions o;
    o.pixels_per_m = k;
    o.draw_route = false;
    o.light = "none";
    o.margin_m = 0.5;
    cv::Mat plan = sim::DrawFloorPlan(*world, o, std::nullopt, {});
    lo_x = world->min_corner().x - o.margin_m;
    hi_y = world->max_corner().y + o.margin_m;
    const int px0 = std::clamp(static_cast<int>((x0 - margin - lo_x) * k), 0, plan.cols - 1);
    const int px1 = std::clamp(static_cast<int>((x1 + margin - lo_x) * k), px0 + 1, plan.cols);
    const int py0 = std::clamp(static_cast<int>((hi_y - y1 - margin) * k), 0, plan.rows - 1);
    const int py1 = std::clamp(static_cast<int>((hi_y - y0 + margin) * k), py0 + 1, plan.rows);
    img = plan(cv::Rect(px0, py0, px1 - px0, py1 - py0)).clone();
    lo_x += px0 / k;
    hi_y -= py0 / k;
  } else {
    img = cv::Mat(static_cast<int>((y1 - y0 + 2 * margin) * k),
                  static_cast<int>((x1 - x0 + 2 * margin) * k), CV_8UC3, cv::Scalar(250, 250, 250));
    lo_x = x0 - margin;
    hi_y = y1 + margin;
  }
  auto px = [&](double x, double y) { return cv::Point2d((x - lo_x) * k, (hi_y - y) * k); };
  const double ch = std::cos(grid.heading_rad), sh = std::sin(grid.heading_rad);
  const double len = grid.spacing_m * 0.42 * k;
  for (int r = 0; r < grid.rows; ++r) {
    for (int c = 0; c < grid.cols; ++c) {
      const size_t i = static_cast<size_t>(r) * grid.cols + c;
      double x, y;
      grid.CellPosition(c, r, x, y);
      const cv::Point2d p = px(x, y);
      if (i >= result.cells.size() || !result.cells[i].present) {
        cv::circle(img, p, 2, cv::Scalar(170, 170, 170), cv::FILLED);
        continue;
      }
      if (c == grid.ref_c && r == grid.ref_r) {
        cv::circle(img, p, 7, cv::Scalar(200, 90, 20), 2, cv::LINE_AA);
        continue;
      }
      const auto& v = result.cells[i].vector;
      if (!v) {
        cv::drawMarker(img, p, cv::Scalar(0, 0, 220), cv::MARKER_TILTED_CROSS, 8, 2);
        continue;
      }
      // Grid axes -> world -> picture (y up).
      const double wx = ch * v->x - sh * v->y, wy = sh * v->x + ch * v->y;
      const double n = std::hypot(wx, wy);
      const cv::Point2d tip = p + cv::Point2d(wx / n * len, -wy / n * len);
      const double ae = result.stats.ae_rad[i];
      cv::arrowedLine(img, p - (tip - p) * 0.6, tip, AeColour(ae), 2, cv::LINE_AA, 0, 0.35);
    }
  }
  Title(img, title);
  return img;
}

cv::Mat DrawAeMap(const GridSpec& grid, const FieldResult& result, const std::string& title) {
  const int cell = 34, top = 24;
  // Row 0 at the bottom, as in the grid's y axis.
  cv::Mat img(top + grid.rows * cell + 4, grid.cols * cell + 4, CV_8UC3, cv::Scalar(250, 250, 250));
  for (int r = 0; r < grid.rows; ++r) {
    for (int c = 0; c < grid.cols; ++c) {
      const size_t i = static_cast<size_t>(r) * grid.cols + c;
      const cv::Rect rect(2 + c * cell, top + (grid.rows - 1 - r) * cell, cell - 2, cell - 2);
      if (i >= result.cells.size() || !result.cells[i].present) {
        cv::rectangle(img, rect, cv::Scalar(210, 210, 210), cv::FILLED);
        continue;
      }
      if (c == grid.ref_c && r == grid.ref_r) {
        cv::rectangle(img, rect, cv::Scalar(200, 90, 20), cv::FILLED);
        continue;
      }
      const double ae = result.stats.ae_rad[i];
      cv::rectangle(img, rect, AeColour(ae), cv::FILLED);
      char buf[16];
      std::snprintf(buf, sizeof buf, "%.0f", DegFromRad(ae));
      cv::putText(img, buf, rect.tl() + cv::Point(4, 21), cv::FONT_HERSHEY_SIMPLEX, 0.38,
                  cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
    }
  }
  Title(img, title);
  return img;
}

cv::Mat DrawHistogram(const WaypointScore& score, const std::string& title) {
  const int bins = static_cast<int>(score.histogram.size());
  const int w = 2 * bins + 60, h = 260, base = h - 30;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(250, 250, 250));
  const int peak = std::max(1, *std::max_element(score.histogram.begin(), score.histogram.end()));
  for (int b = 0; b < bins; ++b) {
    const int bh = static_cast<int>(std::lround(170.0 * score.histogram[b] / peak));
    cv::rectangle(img, cv::Point(30 + 2 * b, base - bh), cv::Point(31 + 2 * b, base),
                  cv::Scalar(160, 90, 30), cv::FILLED);
  }
  cv::line(img, {30, base}, {30 + 2 * bins, base}, cv::Scalar(0, 0, 0));
  for (int deg : {-180, -90, 0, 90, 180}) {
    const int x = 30 + static_cast<int>((deg + 180) / 360.0 * 2 * bins);
    cv::line(img, {x, base}, {x, base + 4}, cv::Scalar(0, 0, 0));
    cv::putText(img, std::to_string(deg), {x - 12, base + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.35,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "S = %.2f (threshold %.2f, max %.2f), %zu matches: %s",
                score.entropy, score.threshold, score.max_entropy, score.matches,
                score.acceptable ? "acceptable" : "rejected");
  cv::putText(img, buf, {30, 40}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
              score.acceptable ? cv::Scalar(0, 140, 0) : cv::Scalar(0, 0, 200), 1, cv::LINE_AA);
  Title(img, title + "  (bearing of positive matches, deg)");
  return img;
}

cv::Mat DrawScatter(const std::vector<double>& x, const std::vector<double>& y,
                    const std::string& x_label, const std::string& y_label,
                    const std::string& title) {
  const int w = 520, h = 380, l = 50, b = 40, t = 30;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(250, 250, 250));
  if (x.empty()) return img;
  const auto [xmin_it, xmax_it] = std::minmax_element(x.begin(), x.end());
  const auto [ymin_it, ymax_it] = std::minmax_element(y.begin(), y.end());
  const double xmin = *xmin_it, xmax = std::max(*xmax_it, xmin + 1e-6);
  const double ymin = std::min(0.0, *ymin_it), ymax = std::max(*ymax_it, ymin + 1e-6);
  auto px = [&](double vx, double vy) {
    return cv::Point(l + static_cast<int>((vx - xmin) / (xmax - xmin) * (w - l - 20)),
                     h - b - static_cast<int>((vy - ymin) / (ymax - ymin) * (h - b - t)));
  };
  cv::rectangle(img, {l, t}, {w - 20, h - b}, cv::Scalar(0, 0, 0));
  for (size_t i = 0; i < x.size(); ++i)
    cv::circle(img, px(x[i], y[i]), 3, cv::Scalar(160, 90, 30), cv::FILLED, cv::LINE_AA);
  char buf[64];
  for (double v : {xmin, xmax}) {
    std::snprintf(buf, sizeof buf, "%.2f", v);
    cv::putText(img, buf, px(v, ymin) + cv::Point(-10, 16), cv::FONT_HERSHEY_SIMPLEX, 0.35,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  for (double v : {ymin, ymax}) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
    cv::putText(img, buf, px(xmin, v) + cv::Point(-40, 4), cv::FONT_HERSHEY_SIMPLEX, 0.35,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  cv::putText(img, x_label, {w / 2 - 60, h - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0),
              1, cv::LINE_AA);
  cv::putText(img, y_label, {4, t - 6}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  Title(img, title);
  return img;
}

double Pearson(const std::vector<double>& x, const std::vector<double>& y) {
  const size_t n = std::min(x.size(), y.size());
  if (n < 3) return std::numeric_limits<double>::quiet_NaN();
  const double mx = std::accumulate(x.begin(), x.begin() + static_cast<long>(n), 0.0) / n;
  const double my = std::accumulate(y.begin(), y.begin() + static_cast<long>(n), 0.0) / n;
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < n; ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  if (sxx <= 0 || syy <= 0) return std::numeric_limits<double>::quiet_NaN();
  return sxy / std::sqrt(sxx * syy);
}

double Spearman(const std::vector<double>& x, const std::vector<double>& y) {
  auto ranks = [](const std::vector<double>& v) {
    std::vector<size_t> order(v.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return v[a] < v[b]; });
    std::vector<double> r(v.size());
    for (size_t i = 0; i < order.size();) {
      size_t j = i;
      while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
      for (size_t k = i; k <= j; ++k) r[order[k]] = 0.5 * static_cast<double>(i + j);
      i = j + 1;
    }
    return r;
  };
  return Pearson(ranks(x), ranks(y));
}

bool WritePng(const std::string& path, const cv::Mat& img) {
  if (!cv::imwrite(path, img)) {
    std::fprintf(stderr, "homing: cannot write %s\n", path.c_str());
    return false;
  }
  return true;
}

}  // namespace omninav::bench
