// Fault scenarios in the simulator, shared by `omninav-bench faults` (prints the README table)
// and tests/sim/faults_test.cpp (asserts on the same reports).
//
// Each scenario teaches the world's route on a fresh simulated robot, sends it to the node
// farthest from where it stands, injects one fault at a defined moment (mid-edge in
// GENERAL_POSITIONING, or in POSE_STABILIZATION for the camera, or during mapping for the
// database), and measures in simulated time:
//   hold_s     fault -> the CiA 402 master holds the wheels at zero (any stop reason; -1: never)
//   stop_s     fault -> both wheels' true speed below 5 mm/s (-1: not applicable / never: a
//              simulated drive reboots in milliseconds, the master re-enables it before the
//              other wheel's ramp has stopped the robot)
//   recover_s  end of the fault -> the goal reached again (-1: never)
//   nothing lost: every node the state machine was told was stored is in the map file, the file
//              passes SQLite's integrity check, and no collision happened.
//
// Thread-safety: one thread.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "drivers/base/status.h"

namespace omninav::roam {

enum class Fault {
  kDriveFault,      // left drive reports a fault (EMCY 0x2310 over-current) mid-edge
  kDriveReboot,     // right drive power-cycles mid-edge (boot-up, defaults, counter restart)
  kBusOff,          // the master's controller goes bus-off for 0.5 s mid-edge
  kDaemonKill,      // the master process dies (kill -9) mid-edge; restarted after 2 s
  kCameraGone,      // the omni camera is gone for 2 s during pose stabilization
  kPersonStanding,  // a person stands 0.9 m in front of the robot for 30 s mid-edge
  kFurnitureMoved,  // a tall cupboard appears next to the goal node after teaching
  kDiskFull,        // the map file cannot grow for two node additions during mapping
  kReadOnly,        // the map file turns read-only for two node additions during mapping
};

const char* FaultName(Fault f);
std::vector<Fault> AllFaults();

struct FaultReport {
  Fault fault{};
  std::string name;
  double hold_s = -1;
  double stop_s = -1;
  double recover_s = -1;
  bool reached = false;       // the goal was reached (within 10 cm) after the fault
  int nodes_acked = 0;        // kNodeStored ok the state machine got
  int nodes_on_disk = 0;      // nodes in the map file afterwards
  int store_failures = 0;     // node additions refused (disk full / read-only scenarios)
  bool integrity_ok = false;  // PRAGMA integrity_check on the map file
  int collisions = 0;
  int relocalizations = 0;  // homing failures that led to relocalize + replan
  double final_error_cm = 0;
  std::string note;
};

// Progress lines: the mission's (nodes, phase changes, contacts) and, for 3 s after the fault,
// the true wheel motion and the master's stop reasons every 50 ms (why a number is what it is).
using FaultTrace = std::function<void(const std::string&)>;

// `world` is a world file (tests use etc/worlds/small.json for speed).
Result<FaultReport> RunFault(Fault fault, const std::string& world, uint64_t seed = 1,
                             const FaultTrace& trace = nullptr);

}  // namespace omninav::roam
