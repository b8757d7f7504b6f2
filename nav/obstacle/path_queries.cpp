#include "nav/obstacle/path_queries.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace omninav::obstacle {
namespace {

constexpr double kTinySpeed = 1e-3;

}  // namespace

int OccupiedCellsInDisc(const ObstacleSnapshot& grid, double cx, double cy, double radius,
                        int stop_at, CellKind kind) {
  const double cell = grid.cell_m;
  const int ix0 = static_cast<int>(std::floor((cx - radius - grid.origin_x_m) / cell));
  const int ix1 = static_cast<int>(std::floor((cx + radius - grid.origin_x_m) / cell));
  const int iy0 = static_cast<int>(std::floor((cy - radius - grid.origin_y_m) / cell));
  const int iy1 = static_cast<int>(std::floor((cy + radius - grid.origin_y_m) / cell));
  int n = 0;
  for (int iy = std::max(iy0, 0); iy <= std::min(iy1, kSnapshotCells - 1); ++iy) {
    for (int ix = std::max(ix0, 0); ix <= std::min(ix1, kSnapshotCells - 1); ++ix) {
      if (!grid.occupied(ix, iy)) continue;
      if (kind == CellKind::kMoving && !grid.moving(ix, iy)) continue;
      const double dx = grid.CellCentreX(ix) - cx, dy = grid.CellCentreY(iy) - cy;
      if (dx * dx + dy * dy <= radius * radius && ++n >= stop_at) return n;
    }
  }
  return n;
}

double DistanceAlongArc(const ObstacleSnapshot& grid, const Pose2& robot, double v_mps,
                        double w_radps, double half_width_m, double lookahead_m) {
  if (grid.occupied_count == 0) return kNoObstacle;
  if (std::fabs(v_mps) < kTinySpeed) {
    return OccupiedCellsInDisc(grid, robot.x_m, robot.y_m, half_width_m, 1) > 0 ? 0.0 : kNoObstacle;
  }
  const double dir = v_mps > 0 ? 1.0 : -1.0;
  const double curvature = w_radps / v_mps;  // signed: d(theta)/ds along the direction of travel
  const double step = 0.5 * grid.cell_m;
  const int n_lat = std::max(1, static_cast<int>(std::ceil(half_width_m / step)));
  for (double s = 0; s <= lookahead_m + 1e-9; s += step) {
    // Pose after travelling arc length s (backwards when dir < 0).
    const double dth = curvature * s * dir;
    double x, y;
    if (std::fabs(curvature) < 1e-6) {
      x = robot.x_m + dir * s * std::cos(robot.theta_rad);
      y = robot.y_m + dir * s * std::sin(robot.theta_rad);
    } else {
      const double r = 1.0 / curvature;
      x = robot.x_m + r * (std::sin(robot.theta_rad + dth) - std::sin(robot.theta_rad));
      y = robot.y_m - r * (std::cos(robot.theta_rad + dth) - std::cos(robot.theta_rad));
    }
    const double th = robot.theta_rad + dth;
    const double nx = -std::sin(th), ny = std::cos(th);  // lateral unit vector
    for (int k = -n_lat; k <= n_lat; ++k) {
      const double off = std::clamp(k * step, -half_width_m, half_width_m);
      if (grid.OccupiedAt(x + off * nx, y + off * ny)) return s;
    }
  }
  return kNoObstacle;
}

double NearestInSector(const ObstacleSnapshot& grid, const Pose2& robot, double min_bearing_rad,
                       double max_bearing_rad, double max_range_m, CellKind kind) {
  if (grid.occupied_count == 0) return kNoObstacle;
  const double cell = grid.cell_m;
  const int ix0 =
      std::max(0, static_cast<int>(std::floor((robot.x_m - max_range_m - grid.origin_x_m) / cell)));
  const int ix1 =
      std::min(kSnapshotCells - 1,
               static_cast<int>(std::floor((robot.x_m + max_range_m - grid.origin_x_m) / cell)));
  const int iy0 =
      std::max(0, static_cast<int>(std::floor((robot.y_m - max_range_m - grid.origin_y_m) / cell)));
  const int iy1 =
      std::min(kSnapshotCells - 1,
               static_cast<int>(std::floor((robot.y_m + max_range_m - grid.origin_y_m) / cell)));
  double best = kNoObstacle;
  for (int iy = iy0; iy <= iy1; ++iy) {
    for (int ix = ix0; ix <= ix1; ++ix) {
      if (!grid.occupied(ix, iy)) continue;
      if (kind == CellKind::kMoving && !grid.moving(ix, iy)) continue;
      const double dx = grid.CellCentreX(ix) - robot.x_m, dy = grid.CellCentreY(iy) - robot.y_m;
      const double r = std::hypot(dx, dy);
      if (r > max_range_m || r >= best) continue;
      const double b = WrapAngle(std::atan2(dy, dx) - robot.theta_rad);
      if (b >= min_bearing_rad && b <= max_bearing_rad) best = r;
    }
  }
  return best;
}

double SpeedScaleForClearance(double distance_m, double stop_m, double slow_m) {
  if (!(distance_m > stop_m)) return 0.0;
  if (distance_m >= slow_m || slow_m <= stop_m) return 1.0;
  return (distance_m - stop_m) / (slow_m - stop_m);
}

Twist ContourFollowCommand(const ObstacleSnapshot& grid, const Pose2& robot, int side,
                           const ContourParams& p) {
  const double s = side >= 0 ? 1.0 : -1.0;
  constexpr double kFront = 35.0 * M_PI / 180.0;
  constexpr double kSideLo = 20.0 * M_PI / 180.0, kSideHi = 160.0 * M_PI / 180.0;
  const double front = NearestInSector(grid, robot, -kFront, kFront, p.sense_range_m);
  const double side_d = s > 0 ? NearestInSector(grid, robot, kSideLo, kSideHi, p.sense_range_m)
                              : NearestInSector(grid, robot, -kSideHi, -kSideLo, p.sense_range_m);
  Twist out;
  if (front < p.front_stop_m) {
    // Blocked ahead: turn away from the followed side on the spot.
    out.w_radps = -s * p.max_turn_radps;
    return out;
  }
  const double slow = SpeedScaleForClearance(front, p.front_stop_m, p.front_slow_m);
  if (side_d == kNoObstacle) {
    // Contour lost (past a corner): curve toward the side to wrap round the obstacle.
    out.v_mps = p.speed_mps * std::max(0.3, slow);
    out.w_radps = s * p.lost_turn_radps;
    return out;
  }
  const double err = side_d - p.follow_distance_m;  // > 0: too far from the contour
  out.w_radps = std::clamp(s * p.gain_radps_per_m * err, -p.max_turn_radps, p.max_turn_radps);
  out.v_mps = p.speed_mps * std::max(0.3, slow);
  return out;
}

double NearestFreeTurnRate(const ObstacleSnapshot& grid, const Pose2& robot, double v_mps,
                           double w_desired_radps, double w_lo_radps, double w_hi_radps,
                           double half_width_m, double free_path_m) {
  const double lo = std::min(w_lo_radps, w_hi_radps), hi = std::max(w_lo_radps, w_hi_radps);
  const double w0 = std::clamp(w_desired_radps, lo, hi);
  auto is_free = [&](double w) {
    return DistanceAlongArc(grid, robot, v_mps, w, half_width_m, free_path_m) == kNoObstacle;
  };
  if (is_free(w0)) return w0;
  constexpr double kStepRadps = 0.1;
  constexpr double kSlack = 1e-9;  // so that a range of whole steps ends on its bound
  for (double d = kStepRadps; w0 - d >= lo - kSlack || w0 + d <= hi + kSlack; d += kStepRadps) {
    if (w0 + d <= hi + kSlack && is_free(w0 + d)) return w0 + d;
    if (w0 - d >= lo - kSlack && is_free(w0 - d)) return w0 - d;
  }
  // The bounds themselves, when the range is not a whole number of steps from w0.
  if (hi - w0 > kSlack && is_free(hi)) return hi;
  if (w0 - lo > kSlack && is_free(lo)) return lo;
  return std::numeric_limits<double>::quiet_NaN();
}

int ChooseAvoidanceSide(const ObstacleSnapshot& grid, const Pose2& robot, double target_bearing_rad,
                        double half_width_m, double lookahead_m) {
  // Clearance of straight escape rays at 30, 60 and 90 degrees to either side.
  double left = 0, right = 0;
  for (double deg : {30.0, 60.0, 90.0}) {
    const double a = deg * M_PI / 180.0;
    Pose2 l = robot, r = robot;
    l.theta_rad += a;
    r.theta_rad -= a;
    left += std::min(lookahead_m, DistanceAlongArc(grid, l, 1.0, 0.0, half_width_m, lookahead_m));
    right += std::min(lookahead_m, DistanceAlongArc(grid, r, 1.0, 0.0, half_width_m, lookahead_m));
  }
  // Passing on the left keeps the obstacle on the right (side -1) and vice versa.
  if (left > right + grid.cell_m) return -1;
  if (right > left + grid.cell_m) return +1;
  return target_bearing_rad >= 0 ? -1 : +1;
}

double DesiredPanRad(double v_mps, double w_radps, double lookahead_s, double max_pan_rad) {
  double pan = 0;
  if (std::fabs(v_mps) < kTinySpeed) {
    if (std::fabs(w_radps) < 1e-3) return 0.0;
    pan = w_radps * lookahead_s;  // turning in place: look into the turn
  } else {
    const double th = w_radps * lookahead_s;
    double x, y;
    if (std::fabs(w_radps) < 1e-6) {
      x = v_mps * lookahead_s;
      y = 0;
    } else {
      x = v_mps / w_radps * std::sin(th);
      y = v_mps / w_radps * (1.0 - std::cos(th));
    }
    // Reversing: the head cannot look behind the robot; keep it straight.
    if (v_mps < 0) return 0.0;
    pan = std::atan2(y, x);
  }
  return std::clamp(pan, -max_pan_rad, max_pan_rad);
}

}  // namespace omninav::obstacle
