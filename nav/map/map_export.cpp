#include "nav/map/map_export.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace omninav::map {

namespace {

struct Frame {
  double min_x = 0, min_y = 0, scale = 1;
  int width = 100, height = 100, margin = 0;
  cv::Point2d Map(const Pose2d& p) const {
    return {margin + (p.x_m - min_x) * scale, height - margin - (p.y_m - min_y) * scale};
  }
};

Frame MakeFrame(const TopoGraph& g, const DrawOptions& o) {
  Frame f;
  f.margin = o.margin_px;
  double max_x = 1, max_y = 1;
  if (!g.nodes().empty()) {
    f.min_x = f.min_y = 1e300;
    max_x = max_y = -1e300;
    for (const GraphNode& n : g.nodes()) {
      f.min_x = std::min(f.min_x, n.pose.x_m);
      f.min_y = std::min(f.min_y, n.pose.y_m);
      max_x = std::max(max_x, n.pose.x_m);
      max_y = std::max(max_y, n.pose.y_m);
    }
  }
  const double span_x = std::max(1.0, max_x - f.min_x), span_y = std::max(1.0, max_y - f.min_y);
  f.scale = std::min(o.px_per_m, (o.max_size_px - 2.0 * o.margin_px) / std::max(span_x, span_y));
  f.width = std::max(560, static_cast<int>(span_x * f.scale) + 2 * o.margin_px);  // legend fits
  f.height = static_cast<int>(span_y * f.scale) + 2 * o.margin_px + 30;           // + legend strip
  return f;
}

// Red (0) -> yellow (good/2) -> green (>= good), BGR.
cv::Scalar ScoreColor(double score, double good) {
  const double t = std::clamp(score / good, 0.0, 1.0);
  return t < 0.5 ? cv::Scalar(0, 510 * t, 255) : cv::Scalar(0, 255, 255 * (1 - 2 * (t - 0.5)));
}

std::string Hex(const cv::Scalar& bgr) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", static_cast<int>(bgr[2]),
                static_cast<int>(bgr[1]), static_cast<int>(bgr[0]));
  return buf;
}

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else
      out += c;
  }
  return out;
}

void DashedLine(cv::Mat& img, cv::Point2d a, cv::Point2d b, const cv::Scalar& c, int thick) {
  const double len = cv::norm(b - a);
  const int n = std::max(1, static_cast<int>(len / 8));
  for (int i = 0; i < n; i += 2) {
    const cv::Point2d p = a + (b - a) * (static_cast<double>(i) / n);
    const cv::Point2d q = a + (b - a) * (std::min(i + 1.0, static_cast<double>(n)) / n);
    cv::line(img, p, q, c, thick, cv::LINE_AA);
  }
}

}  // namespace

std::string ExportDot(const TopoGraph& g, const DrawOptions& o) {
  std::ostringstream out;
  out << "digraph omninav_map {\n  graph [overlap=true, splines=line];\n"
         "  node [shape=circle, style=filled, fontsize=9, width=0.3, fixedsize=false];\n";
  for (const GraphNode& n : g.nodes()) {
    char pos[64];
    std::snprintf(pos, sizeof pos, "%.3f,%.3f!", n.pose.x_m, n.pose.y_m);
    char score[32];
    std::snprintf(score, sizeof score, "%.2f", n.score);
    out << "  n" << n.id << " [label=\"" << Escape(n.name) << "\\n#" << n.id << " s=" << score
        << "\", pos=\"" << pos << "\", fillcolor=\"" << Hex(ScoreColor(n.score, o.good_score))
        << "\"];\n";
  }
  for (const GraphEdge& e : g.edges()) {
    char cost[32];
    std::snprintf(cost, sizeof cost, "%.2f", e.cost);
    out << "  n" << e.from << " -> n" << e.to << " [label=\"" << cost << "\""
        << (e.blocked ? ", color=red, style=dashed, fontcolor=red" : "") << "];\n";
  }
  out << "}\n";
  return out.str();
}

cv::Mat DrawFloorPlan(const TopoGraph& g, const DrawOptions& o) {
  const Frame f = MakeFrame(g, o);
  cv::Mat img(f.height, f.width, CV_8UC3, cv::Scalar(250, 250, 250));
  // 1 m grid.
  for (double x = std::floor(f.min_x); f.Map({x, 0, 0}).x < f.width; x += 1)
    cv::line(img, {static_cast<int>(f.Map({x, 0, 0}).x), 0},
             {static_cast<int>(f.Map({x, 0, 0}).x), f.height - 30}, cv::Scalar(232, 232, 232));
  for (double y = std::floor(f.min_y); f.Map({0, y, 0}).y > 0; y += 1)
    cv::line(img, {0, static_cast<int>(f.Map({0, y, 0}).y)},
             {f.width, static_cast<int>(f.Map({0, y, 0}).y)}, cv::Scalar(232, 232, 232));
  const bool dense = g.nodes().size() > 300;
  for (const GraphEdge& e : g.edges()) {
    const GraphNode* a = g.FindNode(e.from);
    const GraphNode* b = g.FindNode(e.to);
    if (!a || !b) continue;
    if (e.blocked)
      DashedLine(img, f.Map(a->pose), f.Map(b->pose), cv::Scalar(0, 0, 220), 2);
    else
      cv::line(img, f.Map(a->pose), f.Map(b->pose), cv::Scalar(120, 120, 120), 1, cv::LINE_AA);
  }
  const int r = dense ? 2 : 7;
  for (const GraphNode& n : g.nodes()) {
    const cv::Point2d c = f.Map(n.pose);
    cv::circle(img, c, r, ScoreColor(n.score, o.good_score), cv::FILLED, cv::LINE_AA);
    if (dense) continue;
    cv::circle(img, c, r, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
    const cv::Point2d h =
        c + cv::Point2d(std::cos(n.pose.theta_rad), -std::sin(n.pose.theta_rad)) * (r + 6.0);
    cv::line(img, c, h, cv::Scalar(40, 40, 40), 1, cv::LINE_AA);
    if (o.labels)
      cv::putText(img, n.name, c + cv::Point2d(r + 2, -r - 2), cv::FONT_HERSHEY_SIMPLEX, 0.35,
                  cv::Scalar(30, 30, 30), 1, cv::LINE_AA);
  }
  // Legend: score scale and the blocked-edge style.
  const int y0 = f.height - 22;
  for (int i = 0; i < 100; ++i)
    cv::line(img, {10 + i, y0}, {10 + i, y0 + 12},
             ScoreColor(o.good_score * i / 99.0, o.good_score));
  cv::putText(img, "score 0 .. 0.8 ln256", {115, y0 + 11}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
              cv::Scalar(30, 30, 30), 1, cv::LINE_AA);
  DashedLine(img, {280, y0 + 6.0}, {320, y0 + 6.0}, cv::Scalar(0, 0, 220), 2);
  cv::putText(img, "blocked", {325, y0 + 11}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(30, 30, 30),
              1, cv::LINE_AA);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%zu nodes, %zu edges, grid 1 m", g.nodes().size(),
                g.edges().size());
  cv::putText(img, buf, {400, y0 + 11}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(30, 30, 30), 1,
              cv::LINE_AA);
  return img;
}

std::string ExportSvg(const TopoGraph& g, const DrawOptions& o) {
  const Frame f = MakeFrame(g, o);
  std::ostringstream out;
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << f.width << "\" height=\""
      << f.height << "\" viewBox=\"0 0 " << f.width << " " << f.height << "\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"#fafafa\"/>\n";
  for (const GraphEdge& e : g.edges()) {
    const GraphNode* a = g.FindNode(e.from);
    const GraphNode* b = g.FindNode(e.to);
    if (!a || !b) continue;
    const cv::Point2d p = f.Map(a->pose), q = f.Map(b->pose);
    out << "<line x1=\"" << p.x << "\" y1=\"" << p.y << "\" x2=\"" << q.x << "\" y2=\"" << q.y
        << "\" stroke=\""
        << (e.blocked ? "#dc0000\" stroke-width=\"2\" stroke-dasharray=\"6,4"
                      : "#787878\" stroke-width=\"1")
        << "\"><title>" << e.from << " -&gt; " << e.to << " cost " << e.cost
        << (e.blocked ? " (blocked)" : "") << "</title></line>\n";
  }
  const bool dense = g.nodes().size() > 300;
  for (const GraphNode& n : g.nodes()) {
    const cv::Point2d c = f.Map(n.pose);
    out << "<circle cx=\"" << c.x << "\" cy=\"" << c.y << "\" r=\"" << (dense ? 2 : 7)
        << "\" fill=\"" << Hex(ScoreColor(n.score, o.good_score)) << "\" stroke=\"#3c3c3c\"><title>"
        << Escape(n.name) << " #" << n.id << " score " << n.score << "</title></circle>\n";
    if (!dense && o.labels)
      out << "<text x=\"" << c.x + 9 << "\" y=\"" << c.y - 9 << "\" font-size=\"10\">"
          << Escape(n.name) << "</text>\n";
  }
  out << "</svg>\n";
  return out.str();
}

Result<NodeReport> MakeNodeReport(storage::MapStore& store, const TopoGraph& g, NodeId id,
                                  const DrawOptions& o) {
  auto node = store.GetNode(id);
  if (!node) return node.take_status();
  NodeReport rep;
  const auto out_edges = g.EdgesFrom(id), in_edges = g.EdgesTo(id);
  nlohmann::json j = {
      {"id", node->id},
      {"name", node->name},
      {"created_unix_ms", node->created_unix_ms},
      {"pose", {node->pose.x_m, node->pose.y_m, node->pose.theta_rad}},
      {"score", node->score},
      {"score_good", node->score >= o.good_score},
      {"feature_count", node->features.size()},
      {"panorama_px", {node->features.panorama_width_px, node->features.panorama_height_px}},
      {"histogram_bins", node->histogram.size()},
      {"histogram", node->histogram},
      {"lighting", node->capture.lighting},
      {"mean_intensity", node->capture.mean_intensity},
      {"capture", nlohmann::json::parse(node->capture.extra_json, nullptr, false)},
      {"edges_out", out_edges.size()},
      {"edges_in", in_edges.size()}};
  rep.json = j.dump(2);
  std::ostringstream t;
  char buf[256];
  std::snprintf(
      buf, sizeof buf,
      "node %lld '%s'\n  pose (%.2f, %.2f, %.1f deg)\n  score %.3f (%s 0.8 ln 256)\n"
      "  features %zu, panorama %d x %d\n  histogram %zu bins\n  lighting '%s', mean "
      "intensity %.0f\n",
      static_cast<long long>(node->id), node->name.c_str(), node->pose.x_m, node->pose.y_m,
      node->pose.theta_rad * 180 / M_PI, node->score, node->score >= o.good_score ? ">=" : "<",
      node->features.size(), node->features.panorama_width_px, node->features.panorama_height_px,
      node->histogram.size(), node->capture.lighting.c_str(), node->capture.mean_intensity);
  t << buf;
  for (const GraphEdge& e : out_edges) {
    std::snprintf(buf, sizeof buf, "  -> %lld  d=(%.2f, %.2f, %.1f deg) cost %.2f%s\n",
                  static_cast<long long>(e.to), e.dx_m, e.dy_m, e.dtheta_rad * 180 / M_PI, e.cost,
                  e.blocked ? " BLOCKED" : "");
    t << buf;
  }
  for (const GraphEdge& e : in_edges)
    t << "  <- " << e.from << (e.blocked ? " BLOCKED" : "") << "\n";
  rep.text = t.str();

  // Picture: panorama thumbnail (as stored) with keypoints, and the bearing histogram below.
  const int w = 720;
  cv::Mat pano;
  if (!node->panorama_png.empty()) pano = cv::imdecode(node->panorama_png, cv::IMREAD_COLOR);
  if (pano.empty()) {
    pano = cv::Mat(180, w, CV_8UC3, cv::Scalar(40, 40, 40));
    cv::putText(pano, "no panorama stored", {240, 95}, cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(200, 200, 200), 1, cv::LINE_AA);
  }
  const double sx = static_cast<double>(w) / pano.cols;
  cv::resize(pano, pano, cv::Size(w, std::max(1, static_cast<int>(pano.rows * sx))));
  const double fx = node->features.panorama_width_px > 0
                        ? static_cast<double>(w) / node->features.panorama_width_px
                        : 1.0;
  for (const Feature& f : node->features.features)
    cv::circle(pano,
               {static_cast<int>(static_cast<double>(f.x_px) * fx),
                static_cast<int>(static_cast<double>(f.y_px) * fx)},
               std::max(2, static_cast<int>(static_cast<double>(f.scale) * fx * 0.5)),
               cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
  cv::Mat hist(140, w, CV_8UC3, cv::Scalar(255, 255, 255));
  if (!node->histogram.empty()) {
    const float mx =
        std::max(1e-6f, *std::max_element(node->histogram.begin(), node->histogram.end()));
    const double bw = static_cast<double>(w) / static_cast<double>(node->histogram.size());
    for (size_t i = 0; i < node->histogram.size(); ++i) {
      const int hgt = static_cast<int>(110 * node->histogram[i] / mx);
      cv::rectangle(hist, cv::Point(static_cast<int>(i * bw), 125 - hgt),
                    cv::Point(static_cast<int>((i + 1) * bw), 125), cv::Scalar(180, 120, 40),
                    cv::FILLED);
    }
  }
  std::snprintf(buf, sizeof buf, "%s  score %.2f  features %zu  light %s", node->name.c_str(),
                node->score, node->features.size(), node->capture.lighting.c_str());
  cv::putText(hist, buf, {6, 137}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  cv::vconcat(pano, hist, rep.image);
  return rep;
}

}  // namespace omninav::map
