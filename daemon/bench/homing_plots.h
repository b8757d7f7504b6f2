// Pictures of `omninav-bench homing`: the home-vector field over the floor plan, the per-cell AE
// map, a Fig. 7-style bearing histogram with its score, the Fig. 8 score-vs-AE scatter.
//
// Thread-safety: pure functions.
#pragma once

#include <opencv2/core/mat.hpp>

#include <string>
#include <vector>

#include "daemon/bench/homing_grid.h"
#include "drivers/sim/world.h"
#include "nav/homing/waypoint_score.h"

namespace omninav::bench {

// `world` may be null (dataset runs): the field is then drawn on a blank grid.
cv::Mat DrawField(const sim::World* world, const GridSpec& grid, const FieldResult& result,
                  const std::string& title);
cv::Mat DrawAeMap(const GridSpec& grid, const FieldResult& result, const std::string& title);
cv::Mat DrawHistogram(const WaypointScore& score, const std::string& title);
cv::Mat DrawScatter(const std::vector<double>& x, const std::vector<double>& y,
                    const std::string& x_label, const std::string& y_label,
                    const std::string& title);

// Pearson correlation and Spearman's rank correlation (NaN with fewer than 3 points).
double Pearson(const std::vector<double>& x, const std::vector<double>& y);
double Spearman(const std::vector<double>& x, const std::vector<double>& y);

bool WritePng(const std::string& path, const cv::Mat& img);

}  // namespace omninav::bench
