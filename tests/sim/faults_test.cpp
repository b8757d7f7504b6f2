// Each fault of roam_faults.h survived in the simulator: the wheels stop in bounded time, the
// robot gets to its goal afterwards, no acknowledged node is missing and the map file is sound.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "daemon/bench/roam_faults.h"

namespace omninav::roam {
namespace {

std::string World() {
  const char* src = std::getenv("OMNINAV_SOURCE_DIR");
  return std::string(src ? src : ".") + "/etc/worlds/small.json";
}

FaultReport RunScenario(Fault f) {
  auto r = RunFault(f, World(), 1);
  EXPECT_TRUE(r.ok()) << r.status().message();
  if (!r.ok()) return {};
  std::printf("%s: stop %.3f s, recover %.1f s, nodes %d/%d, integrity %d, collisions %d, %s\n",
              r->name.c_str(), r->stop_s, r->recover_s, r->nodes_acked, r->nodes_on_disk,
              r->integrity_ok, r->collisions, r->note.c_str());
  EXPECT_EQ(r->nodes_acked, r->nodes_on_disk) << "an acknowledged node is missing";
  EXPECT_TRUE(r->integrity_ok);
  EXPECT_EQ(r->collisions, 0);
  return *r;
}

TEST(SimFaults, DriveFaultMidEdgeStopsThenRecovers) {
  const FaultReport r = RunScenario(Fault::kDriveFault);
  EXPECT_GE(r.stop_s, 0);
  EXPECT_LT(r.stop_s, 0.5);
  EXPECT_TRUE(r.reached) << r.note;
}

TEST(SimFaults, DriveRebootMidEdgeStopsThenRecovers) {
  const FaultReport r = RunScenario(Fault::kDriveReboot);
  EXPECT_GE(r.stop_s, 0);
  EXPECT_LT(r.stop_s, 0.5);
  EXPECT_TRUE(r.reached) << r.note;
}

TEST(SimFaults, BusOffStopsThenRecovers) {
  const FaultReport r = RunScenario(Fault::kBusOff);
  EXPECT_GE(r.stop_s, 0);
  EXPECT_LT(r.stop_s, 1.0);
  EXPECT_TRUE(r.reached) << r.note;
}

TEST(SimFaults, DaemonKilledWhileMovingDrivesStopOnTheirOwn) {
  const FaultReport r = RunScenario(Fault::kDaemonKill);
  EXPECT_GE(r.stop_s, 0);
  EXPECT_LT(r.stop_s, 1.0);  // consumer heartbeat 300 ms + quick-stop ramp
  EXPECT_TRUE(r.reached) << r.note;
}

TEST(SimFaults, CameraGoneTwoSecondsHoldsThenHomes) {
  const FaultReport r = RunScenario(Fault::kCameraGone);
  EXPECT_GE(r.stop_s, 0);
  EXPECT_LT(r.stop_s, 1.5);
  EXPECT_TRUE(r.reached) << r.note;
}

TEST(SimFaults, PersonStandingInFrontIsNotHit) {
  const FaultReport r = RunScenario(Fault::kPersonStanding);
  EXPECT_TRUE(r.reached) << r.note;
}

TEST(SimFaults, FurnitureMovedEndsSafely) {
  const FaultReport r = RunScenario(Fault::kFurnitureMoved);
  // Either homing copes with the changed view, or it fails and the robot relocalizes and
  // replans; both without a collision (checked in Run).
  EXPECT_TRUE(r.reached || r.relocalizations > 0) << r.note;
}

TEST(SimFaults, DiskFullDuringMappingLosesNothing) {
  const FaultReport r = RunScenario(Fault::kDiskFull);
  EXPECT_GE(r.store_failures, 2);
}

TEST(SimFaults, ReadOnlyMapDuringMappingLosesNothing) {
  const FaultReport r = RunScenario(Fault::kReadOnly);
  EXPECT_GE(r.store_failures, 2);
}

}  // namespace
}  // namespace omninav::roam
