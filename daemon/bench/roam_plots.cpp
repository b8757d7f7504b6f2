#include "daemon/bench/roam_plots.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "drivers/sim/floor_plan.h"

namespace omninav::roam {
namespace {

cv::Scalar TargetColour(int i) {
  static const cv::Scalar k[] = {{200, 60, 30},  {30, 140, 230}, {60, 170, 60},  {180, 50, 180},
                                 {20, 180, 200}, {90, 90, 220},  {160, 120, 40}, {40, 60, 160}};
  return k[static_cast<size_t>(i) % (sizeof k / sizeof k[0])];
}

Status Write(const std::filesystem::path& p, const cv::Mat& img) {
  if (!cv::imwrite(p.string(), img)) return Status(EIO, "cannot write " + p.string());
  std::printf("wrote %s\n", p.c_str());
  return Status::Ok();
}

}  // namespace

RunRecord RecordOf(const RoamMission& mission) {
  RoamMission& m = const_cast<RoamMission&>(mission);
  RunRecord r;
  r.world = m.robot().world().path;
  r.sim_seconds = m.robot().sim_seconds();
  for (const TaughtNode& n : m.nodes())
    r.nodes.push_back({n.id, n.name, n.true_pose.x_m, n.true_pose.y_m, n.scored && !n.score_ok});
  r.edges = m.edges();
  for (const TrajPoint& p : m.trajectory()) r.trajectory.push_back({p.t_s, p.x, p.y, p.target});
  for (const PhaseSample& p : m.phases()) r.phases.push_back({p.t_s, p.phase});
  for (const TargetResult& t : m.results())
    r.targets.push_back({t.index, t.node, t.reached, t.error_cm, t.heading_err_deg, t.start_s,
                         t.end_s, t.light, t.outcome, t.relocalizations});
  return r;
}

Status WritePlots(const RoamMission& m, const std::string& out_dir) {
  const RunRecord record = RecordOf(m);
  if (Status s = WritePlots(record, const_cast<RoamMission&>(m).robot().world(), out_dir); !s.ok())
    return s;
  // The record too, so the pictures can be drawn again (`omninav-bench plot-run`).
  const std::filesystem::path path = std::filesystem::path(out_dir) / "run.json";
  std::ofstream f(path);
  f << FormatRunRecord(record) << "\n";
  if (!f) return Status(EIO, "cannot write " + path.string());
  std::printf("wrote %s\n", path.c_str());
  return Status::Ok();
}

Status WritePlots(const RunRecord& m, const sim::World& w, const std::string& out_dir) {
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) return Status(EIO, "cannot create " + out_dir + ": " + ec.message());
  const std::filesystem::path dir(out_dir);

  // The map.
  sim::FloorPlanOptions fo;
  fo.pixels_per_m = 60;
  fo.draw_route = false;
  cv::Mat map = sim::DrawFloorPlan(w, fo, std::nullopt, {});
  const sim::Vec2 lo = w.min_corner() - sim::Vec2{fo.margin_m, fo.margin_m};
  const sim::Vec2 hi = w.max_corner() + sim::Vec2{fo.margin_m, fo.margin_m};
  auto px = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround((x - lo.x) * fo.pixels_per_m)),
                     static_cast<int>(std::lround((hi.y - y) * fo.pixels_per_m)));
  };
  const auto& tr = m.trajectory;
  for (size_t i = 1; i < tr.size(); ++i) {
    if (tr[i].target != tr[i - 1].target) continue;
    const cv::Scalar c = tr[i].target < 0 ? cv::Scalar(150, 150, 150) : TargetColour(tr[i].target);
    cv::line(map, px(tr[i - 1].x_m, tr[i - 1].y_m), px(tr[i].x_m, tr[i].y_m), c, 1, cv::LINE_AA);
  }
  for (const auto& [a, b] : m.edges) {
    const RunNode* na = m.node(a);
    const RunNode* nb = m.node(b);
    if (na && nb)
      cv::line(map, px(na->x_m, na->y_m), px(nb->x_m, nb->y_m), cv::Scalar(60, 60, 60), 1,
               cv::LINE_AA);
  }
  for (const RunNode& n : m.nodes) {
    const cv::Scalar c = n.poor ? cv::Scalar(0, 140, 255) : cv::Scalar(40, 160, 40);
    const cv::Point p = px(n.x_m, n.y_m);
    cv::circle(map, p, 6, c, cv::FILLED, cv::LINE_AA);
    cv::putText(map, std::to_string(n.id), p + cv::Point(7, -7), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  cv::putText(
      map,
      "nodes (green ok, orange poor score), edges, teaching path (grey), one colour per target",
      cv::Point(8, map.rows - 8), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
      cv::LINE_AA);
  if (Status s = Write(dir / "roam_map.png", map); !s.ok()) return s;

  // Phases over time.
  const auto& ph = m.phases;
  std::vector<std::string> names = {"READY",
                                    "MAPPING",
                                    "LOCALIZING",
                                    "NAVIGATING/PLANNING",
                                    "NAVIGATING/ALIGNMENT",
                                    "NAVIGATING/GENERAL_POSITIONING",
                                    "NAVIGATING/OBSTACLE_AVOIDANCE",
                                    "NAVIGATING/POSE_STABILIZATION",
                                    "STOPPED",
                                    "FAULT"};
  const double t_end = std::max(1.0, m.sim_seconds);
  const int W = 1400, row = 26, left = 270, H = row * static_cast<int>(names.size()) + 40;
  cv::Mat pic(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  for (size_t i = 0; i < names.size(); ++i) {
    cv::putText(pic, names[i], cv::Point(6, 20 + row * static_cast<int>(i)),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::line(pic, cv::Point(left, 14 + row * static_cast<int>(i)),
             cv::Point(W - 10, 14 + row * static_cast<int>(i)), cv::Scalar(235, 235, 235));
  }
  auto tx = [&](double t) { return left + static_cast<int>((W - 10 - left) * t / t_end); };
  for (size_t i = 0; i < ph.size(); ++i) {
    const double t1 = i + 1 < ph.size() ? ph[i + 1].t_s : t_end;
    const auto it = std::find(names.begin(), names.end(), ph[i].phase);
    const int k = static_cast<int>(it - names.begin());
    if (it == names.end()) continue;
    cv::rectangle(pic, cv::Point(tx(ph[i].t_s), 6 + row * k),
                  cv::Point(std::max(tx(t1), tx(ph[i].t_s) + 1), 22 + row * k), TargetColour(k),
                  cv::FILLED);
  }
  char axis[64];
  std::snprintf(axis, sizeof axis, "simulated time 0 .. %.0f s", t_end);
  cv::putText(pic, axis, cv::Point(left, H - 8), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (Status s = Write(dir / "roam_phases.png", pic); !s.ok()) return s;

  // Final errors per target.
  const auto& rs = m.targets;
  const int EW = 1000, EH = 400, el = 60, eb = 40;
  cv::Mat err(EH, EW, CV_8UC3, cv::Scalar(255, 255, 255));
  const double ymax = 20.0;  // cm
  auto ey = [&](double cm) {
    return EH - eb - static_cast<int>((EH - eb - 20) * std::min(cm, ymax) / ymax);
  };
  for (int cm = 0; cm <= 20; cm += 5) {
    cv::line(err, cv::Point(el, ey(cm)), cv::Point(EW - 10, ey(cm)),
             cm == 10 ? cv::Scalar(0, 0, 220) : cv::Scalar(225, 225, 225), 1);
    cv::putText(err, std::to_string(cm) + " cm", cv::Point(4, ey(cm) + 4), cv::FONT_HERSHEY_SIMPLEX,
                0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  const double n = std::max<size_t>(1, rs.size());
  for (size_t i = 0; i < rs.size(); ++i) {
    const int x = el + static_cast<int>((EW - 20 - el) * (static_cast<double>(i) + 0.5) / n);
    const cv::Scalar c = rs[i].reached ? cv::Scalar(40, 160, 40) : cv::Scalar(0, 0, 220);
    cv::circle(err, cv::Point(x, ey(rs[i].error_cm)), 3, c, cv::FILLED, cv::LINE_AA);
  }
  cv::putText(err, "final position error per target (green reached, red not; red line = 10 cm)",
              cv::Point(el, EH - 12), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  if (Status s = Write(dir / "roam_errors.png", err); !s.ok()) return s;

  std::ofstream csv(dir / "roam_targets.csv");
  csv << "index,node,light,outcome,reached,error_cm,heading_deg,seconds,relocalizations\n";
  for (const auto& r : rs)
    csv << r.index << "," << r.node << "," << r.light << "," << r.outcome << "," << r.reached << ","
        << r.error_cm << "," << r.heading_deg << "," << (r.end_s - r.start_s) << ","
        << r.relocalizations << "\n";
  if (!csv) return Status(EIO, "cannot write roam_targets.csv");
  return Status::Ok();
}

}  // namespace omninav::roam
