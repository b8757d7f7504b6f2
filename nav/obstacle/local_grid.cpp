#include "nav/obstacle/local_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace omninav::obstacle {
namespace {

constexpr int kViewBins = 96;  // angular bins across the view cone for free-space clearing

}  // namespace

Status GridParams::Validate() const {
  if (!(cell_m > 0)) return Status::Invalid("obstacle grid: cell_m must be > 0");
  if (!(max_obstacle_height_m > min_obstacle_height_m && min_obstacle_height_m >= 0)) {
    return Status::Invalid(
        "obstacle grid: need 0 <= min_obstacle_height_m < max_obstacle_height_m");
  }
  if (min_points_per_cell < 1) return Status::Invalid("obstacle grid: min_points_per_cell < 1");
  if (!(hit_evidence > 0 && max_evidence >= hit_evidence && occupied_evidence > 0)) {
    return Status::Invalid("obstacle grid: evidence settings");
  }
  if (!(decay_time_constant_s > 0)) return Status::Invalid("obstacle grid: decay_time_constant_s");
  if (!(miss_factor >= 0 && miss_factor <= 1)) return Status::Invalid("obstacle grid: miss_factor");
  if (!(recentre_distance_m > 0 && recentre_distance_m < 0.5 * kSnapshotCells * cell_m)) {
    return Status::Invalid("obstacle grid: recentre_distance_m");
  }
  if (!std::isfinite(moving_window_s) || !(moving_free_range_m >= 0)) {
    return Status::Invalid("obstacle grid: moving_window_s / moving_free_range_m");
  }
  return Status::Ok();
}

LocalGrid::LocalGrid(const GridParams& params) : params_(params) {
  free_age_s_.fill(kNeverSeenFree);
}

template <typename T>
void LocalGrid::Shift(std::array<T, kCells * kCells>& cells, int dx, int dy, T outside) {
  std::array<T, kCells * kCells> shifted;
  shifted.fill(outside);
  for (int iy = 0; iy < kCells; ++iy) {
    const int sy = iy + dy;
    if (sy < 0 || sy >= kCells) continue;
    for (int ix = 0; ix < kCells; ++ix) {
      const int sx = ix + dx;
      if (sx < 0 || sx >= kCells) continue;
      shifted[Index(ix, iy)] = cells[Index(sx, sy)];
    }
  }
  cells = shifted;
}

bool LocalGrid::CellOf(double x, double y, int& ix, int& iy) const {
  ix = static_cast<int>(std::floor(x / params_.cell_m)) - origin_ix_;
  iy = static_cast<int>(std::floor(y / params_.cell_m)) - origin_iy_;
  return ix >= 0 && iy >= 0 && ix < kCells && iy < kCells;
}

void LocalGrid::Recentre(const Pose2& robot) {
  const int rx = static_cast<int>(std::floor(robot.x_m / params_.cell_m));
  const int ry = static_cast<int>(std::floor(robot.y_m / params_.cell_m));
  const int want_x = rx - kCells / 2, want_y = ry - kCells / 2;
  if (!has_origin_) {
    origin_ix_ = want_x;
    origin_iy_ = want_y;
    has_origin_ = true;
    return;
  }
  const double off = std::hypot(want_x - origin_ix_, want_y - origin_iy_) * params_.cell_m;
  if (off < params_.recentre_distance_m) return;
  const int dx = want_x - origin_ix_, dy = want_y - origin_iy_;
  Shift(evidence_, dx, dy, 0.0f);
  Shift(free_age_s_, dx, dy, kNeverSeenFree);
  Shift(moving_, dx, dy, uint8_t{0});
  origin_ix_ = want_x;
  origin_iy_ = want_y;
}

void LocalGrid::Decay(Timestamp stamp) {
  if (has_stamp_) {
    const double dt = ToSeconds(stamp - last_stamp_);
    if (dt > 0) {
      const float k = static_cast<float>(std::exp(-dt / params_.decay_time_constant_s));
      for (float& e : evidence_) e *= k;
      const float age = static_cast<float>(dt);
      for (float& a : free_age_s_) a = std::min(kNeverSeenFree, a + age);
    }
  }
  if (!has_stamp_ || stamp > last_stamp_) last_stamp_ = stamp;
  has_stamp_ = true;
}

void LocalGrid::Integrate(const Point3* points, size_t count, const Pose2& robot,
                          const ViewCone& view, Timestamp stamp) {
  Recentre(robot);
  Decay(stamp);
  view_heading_rad_ = WrapAngle(robot.theta_rad + view.yaw_rad);
  view_half_angle_rad_ = view.half_angle_rad;
  counts_.fill(0);

  // Per viewing direction: nearest obstacle and farthest anything (floor included).
  std::array<float, kViewBins> nearest_obstacle;
  std::array<float, kViewBins> farthest_seen;
  nearest_obstacle.fill(std::numeric_limits<float>::infinity());
  farthest_seen.fill(0.0f);
  const double bin_width = 2.0 * view.half_angle_rad / kViewBins;
  auto bin_of = [&](double dx, double dy) {
    const double a = WrapAngle(std::atan2(dy, dx) - view.yaw_rad) + view.half_angle_rad;
    const int b = static_cast<int>(std::floor(a / bin_width));
    return (b >= 0 && b < kViewBins) ? b : -1;
  };

  const double c = std::cos(robot.theta_rad), s = std::sin(robot.theta_rad);
  const double view_x = view.origin.x, view_y = view.origin.y;
  for (size_t i = 0; i < count; ++i) {
    const double px = points[i].x, py = points[i].y, pz = points[i].z;
    if (pz < -params_.max_below_floor_m || pz > params_.max_obstacle_height_m) continue;
    const double dx = px - view_x, dy = py - view_y;
    const int b = bin_of(dx, dy);
    const float range = static_cast<float>(std::hypot(dx, dy));
    if (b >= 0)
      farthest_seen[static_cast<size_t>(b)] =
          std::max(farthest_seen[static_cast<size_t>(b)], range);
    if (pz < params_.min_obstacle_height_m) continue;  // floor: free space only
    if (b >= 0) {
      nearest_obstacle[static_cast<size_t>(b)] =
          std::min(nearest_obstacle[static_cast<size_t>(b)], range);
    }
    int ix, iy;
    if (!CellOf(robot.x_m + c * px - s * py, robot.y_m + s * px + c * py, ix, iy)) continue;
    uint16_t& n = counts_[Index(ix, iy)];
    if (n < std::numeric_limits<uint16_t>::max()) ++n;
  }

  // Camera origin in the odometry frame, for the free-space test of each cell.
  const double ox = robot.x_m + c * view_x - s * view_y;
  const double oy = robot.y_m + s * view_x + c * view_y;
  const double yaw_odom = robot.theta_rad + view.yaw_rad;
  const float max_e = static_cast<float>(params_.max_evidence);
  const float hit = static_cast<float>(params_.hit_evidence);
  const float miss = static_cast<float>(params_.miss_factor);
  // How far each viewing direction was seen clear: to the farthest point, short of the nearest
  // obstacle.
  auto clear_to = [&](int b) {
    return std::min(double{farthest_seen[static_cast<size_t>(b)]},
                    double{nearest_obstacle[static_cast<size_t>(b)]} - params_.cell_m);
  };
  // Floor seen there in the open, for moving cells: every direction within a cell's width either
  // side is clear a cell beyond it, inside the view. A cell at a wall's face seen at a grazing
  // angle, or at a jamb's end, is passed by some rays but not all: the wall is met short of it
  // a little to one side. Without this the roam's door jambs and box edges became "moving"
  // when the robot saw them from a new angle (apartment, no people, session 24).
  auto open_around = [&](int b, double range) {
    const int k =
        std::max(1, static_cast<int>(std::ceil(std::atan2(params_.cell_m, range) / bin_width)));
    if (b - k < 0 || b + k >= kViewBins) return false;
    for (int j = b - k; j <= b + k; ++j)
      if (!(range + 2 * params_.cell_m < clear_to(j))) return false;
    return true;
  };
  const float occupied = static_cast<float>(params_.occupied_evidence);
  const float window = static_cast<float>(params_.moving_window_s);
  for (int iy = 0; iy < kCells; ++iy) {
    for (int ix = 0; ix < kCells; ++ix) {
      const size_t i = Index(ix, iy);
      if (counts_[i] >= params_.min_points_per_cell) {
        // Newly occupied where the floor was seen a moment ago: something came in.
        if (evidence_[i] < occupied && window > 0 && free_age_s_[i] <= window) moving_[i] = 1;
        evidence_[i] = std::min(max_e, evidence_[i] + hit);
        continue;
      }
      const double dx = (origin_ix_ + ix + 0.5) * params_.cell_m - ox;
      const double dy = (origin_iy_ + iy + 0.5) * params_.cell_m - oy;
      const double range = std::hypot(dx, dy);
      if (range < view.max_range_m) {
        const double a = WrapAngle(std::atan2(dy, dx) - yaw_odom) + view.half_angle_rad;
        const int b = static_cast<int>(std::floor(a / bin_width));
        // Seen through: something farther was visible in this direction, nothing nearer blocked.
        if (b >= 0 && b < kViewBins && range + params_.cell_m < clear_to(b)) {
          evidence_[i] *= miss;
          if (range <= params_.moving_free_range_m && open_around(b, range)) free_age_s_[i] = 0.0f;
        }
      }
      if (evidence_[i] < occupied) moving_[i] = 0;
    }
  }
}

ObstacleSnapshot LocalGrid::Snapshot() const {
  ObstacleSnapshot snap;
  snap.valid = has_stamp_;
  snap.stamp = last_stamp_;
  snap.cell_m = params_.cell_m;
  snap.origin_x_m = origin_x_m();
  snap.origin_y_m = origin_y_m();
  snap.view_known = has_stamp_;
  snap.view_heading_rad = view_heading_rad_;
  snap.view_half_angle_rad = view_half_angle_rad_;
  const float thr = static_cast<float>(params_.occupied_evidence);
  for (int iy = 0; iy < kCells; ++iy) {
    for (int ix = 0; ix < kCells; ++ix) {
      if (evidence_[Index(ix, iy)] >= thr) {
        snap.set(ix, iy, true);
        snap.set_moving(ix, iy, moving_[Index(ix, iy)] != 0);
        ++snap.occupied_count;
      }
    }
  }
  return snap;
}

}  // namespace omninav::obstacle
