// Metrics of a home-vector field on a grid (homing.md, "The evaluation the paper cites").
//
// Grid coordinates: cell (c, r) sits at (c, r) in grid units; x along columns, y along rows.
//   AE(c, s)  = |wrap(b_hat - b*)|, b* = atan2(y_s - y_c, x_s - x_c)   in [0, pi]
//   AAE(s)    = mean AE over every evaluated cell except s (plus the median)
//   RR        = Moeller's discrete return ratio: from each non-goal cell step to the 8-neighbour
//               closest to the ray of the current cell's home vector (among neighbours with a
//               non-negative projection on it); fail if that neighbour is more than 0.6 cells from
//               the ray, on a cell without a vector, or after 2 x grid-diagonal steps; succeed on
//               reaching the goal. RR = successes / non-goal cells.
// A cell can be absent (inside furniture: no image, not evaluated) or present without a vector
// (homing failed there: AE counts as pi, the worst, and walks through it fail). A walk crosses an
// absent cell on the vector it came with, as a robot keeps its heading across a gap in the
// database; Vardy's obstacle-free grids never see this case.
//
// Thread-safety: plain values and pure functions.
#pragma once

#include <optional>
#include <vector>

namespace omninav {

struct GridVector {
  double x = 0, y = 0;  // home vector in grid axes
};

class HomeField {
 public:
  HomeField(int cols, int rows);
  int cols() const { return cols_; }
  int rows() const { return rows_; }
  bool inside(int c, int r) const { return c >= 0 && r >= 0 && c < cols_ && r < rows_; }

  // Marks a cell as evaluated; `v` empty means homing gave no vector there.
  void Set(int c, int r, std::optional<GridVector> v);
  bool present(int c, int r) const;
  const std::optional<GridVector>& at(int c, int r) const;

 private:
  size_t index(int c, int r) const { return static_cast<size_t>(r) * cols_ + c; }
  int cols_, rows_;
  std::vector<char> present_;
  std::vector<std::optional<GridVector>> vectors_;
};

double AngularError(const GridVector& v, int c, int r, int goal_c, int goal_r);

struct FieldStats {
  double aae_rad = 0;
  double median_ae_rad = 0;
  double rr = 0;
  int cells = 0;               // evaluated non-goal cells
  int failed = 0;              // of those, cells without a vector
  int returned = 0;            // successful walks
  std::vector<double> ae_rad;  // per cell, row-major (NaN for absent cells and the goal)
};

FieldStats EvaluateField(const HomeField& field, int goal_c, int goal_r);

// One RR walk; true when it reaches the goal. `path` (optional) receives the visited cells.
bool ReturnWalk(const HomeField& field, int start_c, int start_r, int goal_c, int goal_r,
                std::vector<std::pair<int, int>>* path = nullptr);

}  // namespace omninav
