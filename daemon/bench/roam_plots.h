// Pictures of a roam run for a person to look at (cv::imwrite PNGs), and a CSV of the targets:
//   roam_map.png     floor plan, taught nodes (green: good score, orange: poor), graph edges and
//                    every trajectory (teaching in grey, targets coloured in turn)
//   roam_phases.png  mode / navigation phase over simulated time
//   roam_errors.png  final position error per target with the 10 cm reach line
//   roam_targets.csv one line per target
//
// Thread-safety: any thread, on a mission nobody else is running.
#pragma once

#include <string>

#include "daemon/bench/roam_mission.h"
#include "daemon/bench/run_record.h"
#include "drivers/base/status.h"
#include "drivers/sim/world.h"

namespace omninav::roam {

// `run` must be in `world`'s frame (true poses).
Status WritePlots(const RunRecord& run, const sim::World& world, const std::string& out_dir);
Status WritePlots(const RoamMission& mission, const std::string& out_dir);
RunRecord RecordOf(const RoamMission& mission);

}  // namespace omninav::roam
