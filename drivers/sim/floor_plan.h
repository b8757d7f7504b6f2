// Floor-plan drawing of a world (walls, boxes, lamps, route, robot, people) for humans to look at.
//
// Thread-safety: pure function.
#pragma once

#include <opencv2/core/mat.hpp>

#include <optional>
#include <string>
#include <vector>

#include "drivers/sim/pose2d.h"
#include "drivers/sim/scene.h"
#include "drivers/sim/world.h"

namespace omninav::sim {

struct FloorPlanOptions {
  double pixels_per_m = 60.0;
  double margin_m = 0.5;
  std::string light = "night";  // lamps of this light are drawn when it exists
  bool draw_route = true;
  double robot_radius_m = 0.25;
};

cv::Mat DrawFloorPlan(const World& world, const FloorPlanOptions& options,
                      const std::optional<Pose2D>& robot, const std::vector<PersonState>& people);

}  // namespace omninav::sim
