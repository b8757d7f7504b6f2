// Each fault of roam_faults.h in the simulator: the wheels are held and stop in bounded time,
// no acknowledged node is missing, the map file is sound, nothing is hit, and the robot gets to
// its goal afterwards. Each scenario runs once per process (RunScenario caches the report) and
// several tests read it.
#include <gtest/gtest.h>

#include <cstdlib>
#include <map>
#include <string>

#include "daemon/bench/roam_faults.h"

namespace omninav::roam {
namespace {

std::string World() {
  const char* src = std::getenv("OMNINAV_SOURCE_DIR");
  return std::string(src ? src : ".") + "/etc/worlds/small.json";
}

// Runs `f` on the first call and checks what every fault must keep; later calls return the
// same report.
const FaultReport& RunScenario(Fault f) {
  static std::map<Fault, FaultReport> done;
  if (auto it = done.find(f); it != done.end()) return it->second;
  FaultReport& rep = done[f];
  auto r = RunFault(f, World(), 1);
  EXPECT_TRUE(r.ok()) << r.status().message();
  if (!r.ok()) return rep;
  rep = *r;
  std::printf(
      "%s: held %.3f s, stop %.3f s, recover %.1f s, nodes %d/%d, integrity %d, "
      "collisions %d, %s\n",
      rep.name.c_str(), rep.hold_s, rep.stop_s, rep.recover_s, rep.nodes_acked, rep.nodes_on_disk,
      rep.integrity_ok, rep.collisions, rep.note.c_str());
  EXPECT_EQ(rep.nodes_acked, rep.nodes_on_disk) << "an acknowledged node is missing";
  EXPECT_TRUE(rep.integrity_ok);
  EXPECT_EQ(rep.collisions, 0);
  return rep;
}

TEST(SimFaults, DriveFaultMidEdgeStopsThenRecovers) {
  const FaultReport& r = RunScenario(Fault::kDriveFault);
  EXPECT_GE(r.hold_s, 0);
  EXPECT_LT(r.hold_s, 0.05);
  EXPECT_GE(r.stop_s, 0);
  EXPECT_LT(r.stop_s, 0.5);
  EXPECT_TRUE(r.reached) << r.note;
}

TEST(SimFaults, DriveRebootMidEdgeHoldsThenGoesOn) {
  // The simulated drive is back within milliseconds: the master holds the wheels while it
  // reconfigures and re-enables it, then the mission goes on. The robot need not stop.
  const FaultReport& r = RunScenario(Fault::kDriveReboot);
  EXPECT_GE(r.hold_s, 0);
  EXPECT_LT(r.hold_s, 0.05);
  EXPECT_TRUE(r.reached) << r.note;
}

TEST(SimFaults, BusOffStops) {
  const FaultReport& r = RunScenario(Fault::kBusOff);
  EXPECT_GE(r.hold_s, 0);
  EXPECT_LT(r.hold_s, 0.05);
  EXPECT_GE(r.stop_s, 0);
  EXPECT_LT(r.stop_s, 1.0);
}

// The fault comes in the small world's doorway, where nodes 3 and 4 match about equally
// (second/best > 0.7, localization refused): the reset resumes the leg on odometry instead.
TEST(SimFaults, BusOffRecovers) {
  const FaultReport& r = RunScenario(Fault::kBusOff);
  EXPECT_TRUE(r.reached) << r.note;
  EXPECT_EQ(r.relocalizations, 0) << "resumed on odometry, no homing failure";
}

TEST(SimFaults, DaemonKilledWhileMovingDrivesStopOnTheirOwn) {
  const FaultReport& r = RunScenario(Fault::kDaemonKill);
  EXPECT_GE(r.stop_s, 0);
  EXPECT_LT(r.stop_s, 1.0);  // consumer heartbeat 300 ms + quick-stop ramp
}

// The restarted daemon knows nothing of its pose and localizes in the doorway: refused as
// ambiguous between neighbours, it homes onto the best candidate and localizes again there.
TEST(SimFaults, DaemonKilledRestartRecovers) {
  const FaultReport& r = RunScenario(Fault::kDaemonKill);
  EXPECT_TRUE(r.reached) << r.note;
}

TEST(SimFaults, CameraGoneTwoSecondsHoldsThenHomes) {
  const FaultReport& r = RunScenario(Fault::kCameraGone);
  EXPECT_GE(r.stop_s, 0);
  EXPECT_LT(r.stop_s, 1.5);
  EXPECT_TRUE(r.reached) << r.note;
}

TEST(SimFaults, PersonStandingInFrontIsNotHit) {
  const FaultReport& r = RunScenario(Fault::kPersonStanding);
  EXPECT_TRUE(r.reached) << r.note;
}

TEST(SimFaults, FurnitureMovedEndsSafely) {
  const FaultReport& r = RunScenario(Fault::kFurnitureMoved);
  // Either homing copes with the changed view, or it fails and the robot relocalizes and
  // replans; both without a collision (checked in RunScenario).
  EXPECT_TRUE(r.reached || r.relocalizations > 0) << r.note;
}

TEST(SimFaults, DiskFullDuringMappingLosesNothing) {
  const FaultReport& r = RunScenario(Fault::kDiskFull);
  EXPECT_GE(r.store_failures, 2);
  EXPECT_GE(r.nodes_acked, 4) << "mapping did not go on once the file could grow again";
}

TEST(SimFaults, ReadOnlyMapDuringMappingLosesNothing) {
  const FaultReport& r = RunScenario(Fault::kReadOnly);
  EXPECT_GE(r.store_failures, 2);
  EXPECT_GE(r.nodes_acked, 4) << "mapping did not go on once the file was writable again";
}

}  // namespace
}  // namespace omninav::roam
