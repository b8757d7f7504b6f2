// RunRecord: what a navigation run did, in the world's frame, for pictures and tables — the taught
// nodes, the graph's edges, the true trajectory, the mode/phase over time and one result per
// target. `omninav-bench roam` fills it from its in-process mission; the main job (omninavd driven
// through the CLI, etc/dev/main-job.sh) writes it as JSON from `omninav status` samples and draws
// it with `omninav-bench plot-run`.
//
// JSON layout (all keys required unless marked; unknown keys are errors, like world files):
//   {"world": "apartment.json", "sim_seconds": 812.5,
//    "nodes": [{"id": 1, "name": "p1", "x_m": 1.0, "y_m": 2.0, "poor": false}],
//    "edges": [[1, 2]],
//    "trajectory": [[t_s, x_m, y_m, target]],      target -1 while teaching
//    "phases": [[t_s, "NAVIGATING/ALIGNMENT"]],
//    "targets": [{"index": 0, "node": 3, "reached": true, "error_cm": 3.1,
//                 "heading_deg": 1.2 (optional), "start_s": 10, "end_s": 80,
//                 "light": "day" (optional), "outcome": "reached" (optional)}]}
//
// Thread-safety: plain values and pure functions.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "drivers/base/status.h"

namespace omninav::roam {

struct RunNode {
  uint32_t id = 0;
  std::string name;
  double x_m = 0, y_m = 0;  // true position when taught
  bool poor = false;        // the entropy score called it a poor waypoint
};

struct RunPoint {
  double t_s = 0, x_m = 0, y_m = 0;
  int target = -1;  // index into targets, -1 while teaching
};

struct RunPhase {
  double t_s = 0;
  std::string phase;  // mode, or NAVIGATING/<phase>
};

struct RunTarget {
  int index = 0;
  uint32_t node = 0;
  bool reached = false;
  double error_cm = 0, heading_deg = 0;
  double start_s = 0, end_s = 0;
  std::string light, outcome;
  int relocalizations = 0;
};

struct RunRecord {
  std::string world;
  double sim_seconds = 0;
  std::vector<RunNode> nodes;
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  std::vector<RunPoint> trajectory;
  std::vector<RunPhase> phases;
  std::vector<RunTarget> targets;

  const RunNode* node(uint32_t id) const;
};

// Errors name `source` and the JSON path ("run.json: targets[3].error_cm: not a number").
Result<RunRecord> ParseRunRecord(const std::string& text, const std::string& source);
Result<RunRecord> LoadRunRecord(const std::string& path);
std::string FormatRunRecord(const RunRecord& record);

}  // namespace omninav::roam
