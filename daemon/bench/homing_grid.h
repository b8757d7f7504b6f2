// The grid database of `omninav-bench homing`: a Vardy-style grid of views rendered in a simulated
// world (or read from a real database), features cached per cell, and the home-vector field of a
// method against one reference cell.
//
// Grid frame: cell (c, r) sits at origin + c * spacing * a + r * spacing * b in the world, with
// a = (cos h, sin h), b = (-sin h, cos h), h = the grid heading. The robot's heading at every cell
// is h (the grid's "heading 0") plus an optional random roll of the current view, which is undone
// when the home vector is expressed in grid axes.
//
// Thread-safety: RenderGrid() uses `threads` worker threads internally; everything else is
// single-threaded.
#pragma once

#include <opencv2/core/mat.hpp>

#include <optional>
#include <string>
#include <vector>

#include "drivers/base/status.h"
#include "drivers/sim/world.h"
#include "nav/homing/grid_evaluation.h"
#include "nav/homing/visual_homing.h"
#include "nav/vision/feature_set.h"

namespace omninav::bench {

struct GridSpec {
  int cols = 10, rows = 17;
  double spacing_m = 0.30;
  double origin_x_m = 0, origin_y_m = 0;
  double heading_rad = 0;
  int ref_c = 2, ref_r = 3;

  void CellPosition(int c, int r, double& x, double& y) const;
};

// Cells a robot of `robot_radius_m` can stand on, in sight of the reference cell, and reach from
// it by straight 8-neighbour steps (furniture, walls and other rooms excluded); row-major.
std::vector<char> ReachableCells(const sim::World& world, const GridSpec& grid,
                                 double robot_radius_m);

// Places the grid (origin and heading 0 or 90 deg) to cover many reachable cells near the world's
// start pose (cells - 10 x distance of the reference cell from the start, in metres). Used when
// --origin is not given.
GridSpec AutoPlaceGrid(const sim::World& world, GridSpec grid, double robot_radius_m);

struct Condition {
  std::string light = "day";
  int people = 0;
  uint64_t seed = 1;
  bool roll = false;
  std::string Key() const { return light + "/" + std::to_string(people); }
};

struct CellView {
  bool present = false;
  double roll_rad = 0;  // robot heading minus grid heading
  FeatureSet features;
  cv::Mat panorama;  // kept only for the cells that are drawn (reference)
};

struct GridViews {
  std::vector<CellView> cells;  // row-major
  int skipped = 0;              // cells not reachable
  double seconds = 0;           // wall time to render + extract
};

// Renders every present cell under `cond` and extracts its features. The reference cell is
// rendered without roll. `keep_panorama_of` (cell index, or kKeepAllPanoramas) keeps panoramas.
inline constexpr int kKeepAllPanoramas = -2;
Result<GridViews> RenderGrid(const sim::World& world, const OmniCalibration& calibration,
                             const GridSpec& grid, const std::vector<char>& present,
                             const Condition& cond, const VisualHomingOptions& options, int threads,
                             int keep_panorama_of = -1);

// Reads a Vardy-layout database: DIR/<x>_<y>.pgm (x = column, y = row), panoramas in Vardy's
// bearing convention over [min_elev, max_elev]. Missing files are absent cells.
Result<GridViews> ReadDataset(const std::string& dir, const PanoramaGeometry& geometry,
                              const FeatureOptions& features, int& cols, int& rows);

// Writes panoramas in that layout (so a real database and ours go through the same reader).
Status WriteDataset(const std::string& dir, const GridViews& views, int cols);

struct CellResult {
  bool present = false;
  HomingObservation obs;
  std::optional<GridVector> vector;  // grid axes
};

struct FieldResult {
  std::vector<CellResult> cells;
  HomeField field{0, 0};
  FieldStats stats;
  double seconds = 0;
};

FieldResult EvaluateReference(const VisualHoming& vh, const GridViews& current,
                              const FeatureSet& reference, int cols, int rows, int ref_c,
                              int ref_r);

}  // namespace omninav::bench
