// The paper's Fig. 6: 160 point features on the walls of a room, either isotropic (all around) or
// mostly from one direction; Eq. 1 scale-only homing drives a differential-drive robot (Eq. 4)
// from the same start to the same goal in both. Feature *distribution*, not count, decides the
// path: the one-sided set pulls the robot along a detour.
//
// Thread-safety: pure function.
#pragma once

#include <opencv2/core/mat.hpp>

#include <string>
#include <vector>

#include "nav/homing/drive_law.h"
#include "nav/homing/scale_homing.h"

namespace omninav::bench {

struct Fig6Run {
  std::string name;
  std::vector<std::pair<double, double>> landmarks;
  std::vector<std::pair<double, double>> path;
  bool reached = false;
  double path_length_m = 0;
  double straight_m = 0;
  double time_s = 0;
  double final_error_m = 0;
  double mean_abs_domega = 0;  // rad/s^2: control smoothness (lower is smoother)
  double total_turn_rad = 0;   // sum |d heading|
};

std::vector<Fig6Run> RunFig6(const ScaleHomingOptions& homing, const DriveLawOptions& drive,
                             uint64_t seed);
cv::Mat DrawFig6(const std::vector<Fig6Run>& runs);

}  // namespace omninav::bench
