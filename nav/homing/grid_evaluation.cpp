#include "nav/homing/grid_evaluation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "nav/vision/angles.h"

namespace omninav {

HomeField::HomeField(int cols, int rows)
    : cols_(std::max(0, cols)),
      rows_(std::max(0, rows)),
      present_(static_cast<size_t>(cols_) * static_cast<size_t>(rows_), 0),
      vectors_(present_.size()) {}

void HomeField::Set(int c, int r, std::optional<GridVector> v) {
  if (!inside(c, r)) return;
  present_[index(c, r)] = 1;
  if (v && !(std::isfinite(v->x) && std::isfinite(v->y))) v.reset();
  vectors_[index(c, r)] = v;
}

bool HomeField::present(int c, int r) const {
  return inside(c, r) && present_[index(c, r)];
}

const std::optional<GridVector>& HomeField::at(int c, int r) const {
  static const std::optional<GridVector> kNone;
  return inside(c, r) ? vectors_[index(c, r)] : kNone;
}

double AngularError(const GridVector& v, int c, int r, int goal_c, int goal_r) {
  if (v.x == 0 && v.y == 0) return kPi;  // no direction at all: the worst error
  const double truth = std::atan2(goal_r - r, goal_c - c);
  return std::abs(WrapPi(std::atan2(v.y, v.x) - truth));
}

bool ReturnWalk(const HomeField& field, int start_c, int start_r, int goal_c, int goal_r,
                std::vector<std::pair<int, int>>* path) {
  const double diagonal = std::hypot(field.cols(), field.rows());
  const int max_steps = static_cast<int>(std::ceil(2.0 * diagonal));
  int c = start_c, r = start_r;
  if (path) path->assign(1, {c, r});
  double ux = 0, uy = 0;
  for (int step = 0; step < max_steps; ++step) {
    if (c == goal_c && r == goal_r) return true;
    if (field.present(c, r)) {
      const auto& v = field.at(c, r);
      if (!v) return false;
      const double n = std::hypot(v->x, v->y);
      if (n == 0) return false;
      ux = v->x / n;
      uy = v->y / n;
    } else if (step == 0 || (ux == 0 && uy == 0)) {
      return false;  // an absent cell with no vector to coast on
    }
    double best_dist = std::numeric_limits<double>::infinity();
    int bc = -1, br = -1;
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        if (dc == 0 && dr == 0) continue;
        if (!field.inside(c + dc, r + dr)) continue;
        if (dc * ux + dr * uy < 0) continue;  // behind the ray
        const double dist = std::abs(dc * uy - dr * ux);
        if (dist < best_dist) {
          best_dist = dist;
          bc = c + dc;
          br = r + dr;
        }
      }
    }
    if (bc < 0 || best_dist > 0.6) return false;
    c = bc;
    r = br;
    if (path) path->push_back({c, r});
  }
  return c == goal_c && r == goal_r;
}

FieldStats EvaluateField(const HomeField& field, int goal_c, int goal_r) {
  FieldStats s;
  s.ae_rad.assign(static_cast<size_t>(field.cols()) * static_cast<size_t>(field.rows()),
                  std::numeric_limits<double>::quiet_NaN());
  std::vector<double> errors;
  for (int r = 0; r < field.rows(); ++r) {
    for (int c = 0; c < field.cols(); ++c) {
      if (!field.present(c, r) || (c == goal_c && r == goal_r)) continue;
      ++s.cells;
      const auto& v = field.at(c, r);
      double ae = kPi;
      if (v)
        ae = AngularError(*v, c, r, goal_c, goal_r);
      else
        ++s.failed;
      s.ae_rad[static_cast<size_t>(r) * static_cast<size_t>(field.cols()) +
               static_cast<size_t>(c)] = ae;
      errors.push_back(ae);
      if (ReturnWalk(field, c, r, goal_c, goal_r)) ++s.returned;
    }
  }
  if (s.cells == 0) return s;
  double sum = 0;
  for (double e : errors) sum += e;
  s.aae_rad = sum / static_cast<double>(errors.size());
  std::sort(errors.begin(), errors.end());
  const size_t m = errors.size();
  s.median_ae_rad = m % 2 ? errors[m / 2] : 0.5 * (errors[m / 2 - 1] + errors[m / 2]);
  s.rr = static_cast<double>(s.returned) / s.cells;
  return s;
}

}  // namespace omninav
