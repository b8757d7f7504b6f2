#include "drivers/sim/floor_plan.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace omninav::sim {

cv::Mat DrawFloorPlan(const World& world, const FloorPlanOptions& o,
                      const std::optional<Pose2D>& robot, const std::vector<PersonState>& people) {
  const Vec2 lo = world.min_corner() - Vec2{o.margin_m, o.margin_m};
  const Vec2 hi = world.max_corner() + Vec2{o.margin_m, o.margin_m};
  const double k = o.pixels_per_m;
  const int w = std::max(1, static_cast<int>((hi.x - lo.x) * k));
  const int h = std::max(1, static_cast<int>((hi.y - lo.y) * k));
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(250, 250, 250));
  // y north is up in the picture.
  auto px = [&](Vec2 p) {
    return cv::Point(static_cast<int>(std::lround((p.x - lo.x) * k)),
                     static_cast<int>(std::lround((hi.y - p.y) * k)));
  };
  const int lw = std::max(1, static_cast<int>(k / 20));
  // A 1 m grid.
  for (double x = std::ceil(lo.x); x <= hi.x; x += 1.0)
    cv::line(img, px({x, lo.y}), px({x, hi.y}), cv::Scalar(232, 232, 232), 1);
  for (double y = std::ceil(lo.y); y <= hi.y; y += 1.0)
    cv::line(img, px({lo.x, y}), px({hi.x, y}), cv::Scalar(232, 232, 232), 1);
  if (auto it = world.lights.find(o.light); it != world.lights.end())
    for (const Lamp& l : it->second.lamps) {
      cv::circle(img, px(l.at), static_cast<int>(l.radius_m * k), cv::Scalar(170, 235, 255),
                 cv::FILLED);
      cv::circle(img, px(l.at), lw * 2, cv::Scalar(0, 170, 230), cv::FILLED);
    }
  for (const Box& b : world.boxes) {
    Vec2 c[4];
    b.shape.Corners(c);
    std::vector<cv::Point> poly;
    for (auto& p : c) poly.push_back(px(p));
    cv::fillConvexPoly(img, poly, cv::Scalar(150, 185, 205));
    cv::polylines(img, poly, true, cv::Scalar(60, 90, 120), 1, cv::LINE_AA);
  }
  for (const Wall& wl : world.walls) {
    cv::line(img, px(wl.from), px(wl.to), cv::Scalar(40, 40, 40), lw * 2, cv::LINE_AA);
    for (const Picture& p : wl.pictures) {  // pictures as a coloured stripe along the wall
      const Vec2 d = (wl.to - wl.from) * (1.0 / wl.length_m());
      cv::line(img, px(wl.from + d * p.u0_m), px(wl.from + d * (p.u0_m + p.width_m)),
               cv::Scalar(40, 40, 220), lw * 3, cv::LINE_AA);
    }
  }
  if (o.draw_route && !world.route.empty()) {
    for (size_t i = 0; i + 1 < world.route.size(); ++i)
      cv::line(img, px(world.route[i]), px(world.route[i + 1]), cv::Scalar(60, 170, 60), lw,
               cv::LINE_AA);
    for (size_t i = 0; i < world.route.size(); ++i) {
      cv::circle(img, px(world.route[i]), lw * 3, cv::Scalar(40, 140, 40), cv::FILLED, cv::LINE_AA);
      cv::putText(img, std::to_string(i), px(world.route[i]) + cv::Point(lw * 3, -lw * 3),
                  cv::FONT_HERSHEY_SIMPLEX, 0.35 * k / 60, cv::Scalar(20, 100, 20), 1, cv::LINE_AA);
    }
  }
  for (const PersonState& p : people)
    cv::circle(img, px(p.position), static_cast<int>(world.people.radius_m * k),
               cv::Scalar(60, 60, 220), cv::FILLED, cv::LINE_AA);
  if (robot) {
    const Vec2 c{robot->x_m, robot->y_m};
    cv::circle(img, px(c), static_cast<int>(o.robot_radius_m * k), cv::Scalar(200, 120, 30), lw,
               cv::LINE_AA);
    const Vec2 nose = c + Vec2{std::cos(robot->heading_rad), std::sin(robot->heading_rad)} *
                              (o.robot_radius_m * 1.6);
    cv::arrowedLine(img, px(c), px(nose), cv::Scalar(200, 120, 30), lw, cv::LINE_AA, 0, 0.3);
  }
  cv::putText(img, world.name + "  (1 m grid)", cv::Point(6, 16), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  return img;
}

}  // namespace omninav::sim
