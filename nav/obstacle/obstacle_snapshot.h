// ObstacleSnapshot: the small, trivially copyable picture of the local occupancy grid that the
// obstacle thread publishes to the control thread through a Latest<ObstacleSnapshot>.
//
// It is a bitmap of kSnapshotCells x kSnapshotCells cells (80 x 80 at 5 cm = 4 x 4 m, 800 bytes)
// whose axes are aligned with the *odometry* frame and whose centre is where the robot was when
// the grid was last recentred. Keeping the grid in the odometry frame (not the robot frame) is
// what lets an obstacle that the pan head has looked away from stay in memory while the robot
// follows its contour; the control thread queries it with its current odometry pose.
//
// Thread-safety: plain value. Written by the obstacle thread, read (copied) by the control thread.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "drivers/base/time.h"

namespace omninav::obstacle {

inline constexpr int kSnapshotCells = 80;
inline constexpr int kSnapshotWords = (kSnapshotCells * kSnapshotCells + 63) / 64;

struct ObstacleSnapshot {
  Timestamp stamp{0};  // stamp of the newest stereo frame folded into the grid
  bool valid = false;  // false until the first stereo frame was processed
  double cell_m = 0.05;
  // Odometry-frame coordinates of the outer corner of cell (0, 0); cell (ix, iy) covers
  // [origin_x_m + ix*cell_m, +cell_m) x [origin_y_m + iy*cell_m, +cell_m).
  double origin_x_m = 0;
  double origin_y_m = 0;
  uint32_t occupied_count = 0;
  // Where the newest frame looked: its optical axis in the odometry frame (the robot's heading
  // at exposure plus the head's pan) and its horizontal half field of view. What lies outside
  // is only as fresh as the frames that did look there; the state machine does not start to
  // drive along an arc the head has not looked along (Params::look_before_start_rad).
  bool view_known = false;
  double view_heading_rad = 0;
  double view_half_angle_rad = 0;
  std::array<uint64_t, kSnapshotWords> bits{};
  // Occupied cells the grid saw something come into (obstacle::GridParams::moving_window_s): a
  // subset of the occupied ones.
  std::array<uint64_t, kSnapshotWords> moving_bits{};

  static constexpr int size() { return kSnapshotCells; }
  bool occupied(int ix, int iy) const {
    if (ix < 0 || iy < 0 || ix >= kSnapshotCells || iy >= kSnapshotCells) return false;
    const int i = iy * kSnapshotCells + ix;
    return (bits[static_cast<size_t>(i / 64)] >> (i % 64)) & 1u;
  }
  bool moving(int ix, int iy) const {
    if (ix < 0 || iy < 0 || ix >= kSnapshotCells || iy >= kSnapshotCells) return false;
    const int i = iy * kSnapshotCells + ix;
    return (moving_bits[static_cast<size_t>(i / 64)] >> (i % 64)) & 1u;
  }
  void set(int ix, int iy, bool on) { Set(bits, ix, iy, on); }
  void set_moving(int ix, int iy, bool on) { Set(moving_bits, ix, iy, on); }
  // Cells outside the grid are unknown and reported free: the grid covers the look-ahead.
  bool OccupiedAt(double x_odom_m, double y_odom_m) const {
    const double fx = (x_odom_m - origin_x_m) / cell_m;
    const double fy = (y_odom_m - origin_y_m) / cell_m;
    if (!(fx >= 0 && fy >= 0)) return false;
    return occupied(static_cast<int>(fx), static_cast<int>(fy));
  }
  double CellCentreX(int ix) const { return origin_x_m + (ix + 0.5) * cell_m; }
  double CellCentreY(int iy) const { return origin_y_m + (iy + 0.5) * cell_m; }

 private:
  static void Set(std::array<uint64_t, kSnapshotWords>& words, int ix, int iy, bool on) {
    if (ix < 0 || iy < 0 || ix >= kSnapshotCells || iy >= kSnapshotCells) return;
    const int i = iy * kSnapshotCells + ix;
    const uint64_t m = uint64_t{1} << (i % 64);
    auto& w = words[static_cast<size_t>(i / 64)];
    w = on ? (w | m) : (w & ~m);
  }
};

static_assert(std::is_trivially_copyable_v<ObstacleSnapshot>);

}  // namespace omninav::obstacle
