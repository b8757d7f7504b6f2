// LocalGrid: the robot-centred occupancy grid the stereo points are folded into, kept in the
// odometry frame (4 x 4 m at 5 cm by default, recentred in whole cells as the robot moves).
//
// Each cell holds evidence that decays exponentially with time (decay_time_constant_s), so
// what the pan head looked at a moment ago is remembered while the robot drives round it, and
// what moved away (a person) fades. A frame adds evidence to cells with enough obstacle points
// and clears cells it saw through (the floor or a farther obstacle was visible behind them in
// the same direction), so a person who walked off is forgotten at once where the head looks.
// Points count as obstacles only between min_obstacle_height_m and max_obstacle_height_m above
// the floor: the floor itself is free space, and what is above the robot cannot be hit.
//
// A cell is also marked *moving* when it becomes occupied where the floor was seen, within
// moving_free_range_m of the camera, less than moving_window_s before: something came there
// (a person walking), as opposed to a wall or furniture, which is occupied from the first look.
// The mark lasts while the cell stays occupied. The state machine's speed limit beside the
// robot reads it (sm::Params::side_limit_*): it slows for people, not for door jambs.
//
// Thread-safety: one owner, the obstacle thread. Its Snapshot() is what crosses to the control
// thread (through Latest<ObstacleSnapshot>). Integrate() does not allocate.
#pragma once

#include <array>
#include <cstddef>

#include "drivers/base/status.h"
#include "drivers/base/time.h"
#include "nav/obstacle/obstacle_snapshot.h"
#include "nav/obstacle/point3.h"
#include "nav/obstacle/pose2.h"

namespace omninav::obstacle {

struct GridParams {
  double cell_m = 0.05;
  double min_obstacle_height_m = 0.06;  // below: floor (free space)
  double max_obstacle_height_m = 1.0;   // the robot's height: above it nothing is in the way
  double max_below_floor_m = 0.15;      // points further below the floor are noise, ignored
  int min_points_per_cell = 10;         // per frame, to count as a hit (a 5 cm column of a real
                                        // obstacle holds hundreds at 320x240-equivalent density)
  double hit_evidence = 1.0;
  double max_evidence = 4.0;
  double occupied_evidence = 0.6;  // at or above: occupied (one hit lasts ~2 s out of view)
  double decay_time_constant_s = 4.0;
  double miss_factor = 0.25;         // a cell seen through in a frame keeps this share
  double recentre_distance_m = 0.4;  // recentre when the robot is this far from the centre
  // Moving cells (above). The range bound keeps far floor, where stereo depth is coarse (its
  // error grows with the square of the range), out of the test; <= 0 window: no cell is ever
  // moving.
  double moving_window_s = 2.0;
  double moving_free_range_m = 2.5;
  Status Validate() const;
};

// What the camera could see in one frame, for clearing free space.
struct ViewCone {
  Point3 origin;       // camera optical centre, robot frame
  double yaw_rad = 0;  // optical axis direction in the robot frame (pan)
  double half_angle_rad = 0.5;
  double max_range_m = 3.5;
};

class LocalGrid {
 public:
  static constexpr int kCells = kSnapshotCells;

  explicit LocalGrid(const GridParams& params = {});

  // Folds one frame into the grid: points in the robot frame, the robot's odometry pose at the
  // frame's exposure, what the camera could see. Decays first by the time since the last frame.
  void Integrate(const Point3* points, size_t count, const Pose2& robot_odom, const ViewCone& view,
                 Timestamp stamp);

  ObstacleSnapshot Snapshot() const;
  float evidence(int ix, int iy) const { return evidence_[Index(ix, iy)]; }
  bool moving(int ix, int iy) const { return moving_[Index(ix, iy)] != 0; }
  double origin_x_m() const { return origin_ix_ * params_.cell_m; }
  double origin_y_m() const { return origin_iy_ * params_.cell_m; }
  const GridParams& params() const { return params_; }

 private:
  static constexpr float kNeverSeenFree = 1e9f;
  static size_t Index(int ix, int iy) { return static_cast<size_t>(iy * kCells + ix); }
  template <typename T>
  void Shift(std::array<T, kCells * kCells>& cells, int dx, int dy, T outside);
  void Recentre(const Pose2& robot);
  void Decay(Timestamp stamp);
  // Cell of an odometry-frame point; false outside the grid.
  bool CellOf(double x, double y, int& ix, int& iy) const;

  GridParams params_;
  int origin_ix_ = 0, origin_iy_ = 0;  // odometry-frame index of cell (0, 0)
  bool has_origin_ = false;
  Timestamp last_stamp_{0};
  double view_heading_rad_ = 0, view_half_angle_rad_ = 0;  // of the newest frame (Snapshot)
  bool has_stamp_ = false;
  std::array<float, kCells * kCells> evidence_{};
  // Seconds since each cell was last seen through within moving_free_range_m (kNeverSeenFree
  // when never), and whether it is moving (above).
  std::array<float, kCells * kCells> free_age_s_;
  std::array<uint8_t, kCells * kCells> moving_{};
  std::array<uint16_t, kCells * kCells> counts_{};  // per-frame point counts
};

}  // namespace omninav::obstacle
