#include "daemon/bench/roam_faults.h"

#include <linux/can/error.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "daemon/bench/roam_mission.h"

namespace omninav::roam {
namespace {

constexpr double kStoppedMps = 0.005;

can_frame ErrorFrame(canid_t cls) {
  can_frame f{};
  f.can_id = CAN_ERR_FLAG | cls;
  f.len = CAN_ERR_DLC;
  return f;
}

// The node farthest (straight line) from the robot's current node.
uint32_t FarthestNode(const RoamMission& m) {
  const uint32_t cur = m.state().current_node;
  const TaughtNode* c = m.node(cur);
  uint32_t best = m.nodes().back().id;
  double best_d = -1;
  for (const TaughtNode& n : m.nodes()) {
    if (n.id == cur || c == nullptr) continue;
    const double d =
        std::hypot(n.true_pose.x_m - c->true_pose.x_m, n.true_pose.y_m - c->true_pose.y_m);
    if (d > best_d) {
      best_d = d;
      best = n.id;
    }
  }
  return best;
}

bool Stopped(RoamRobot& r) {
  return std::fabs(r.true_speed_mps()) < kStoppedMps && std::fabs(r.true_turn_radps()) < 0.02;
}

}  // namespace

const char* FaultName(Fault f) {
  switch (f) {
    case Fault::kDriveFault:
      return "drive fault mid-edge";
    case Fault::kDriveReboot:
      return "drive reboot mid-edge";
    case Fault::kBusOff:
      return "CAN bus-off 0.5 s";
    case Fault::kDaemonKill:
      return "daemon kill -9 while moving";
    case Fault::kCameraGone:
      return "omni camera gone 2 s";
    case Fault::kPersonStanding:
      return "person standing in front 30 s";
    case Fault::kFurnitureMoved:
      return "furniture moved at the goal";
    case Fault::kDiskFull:
      return "disk full during mapping";
    case Fault::kReadOnly:
      return "map file read-only during mapping";
  }
  return "?";
}

std::vector<Fault> AllFaults() {
  return {Fault::kDriveFault,     Fault::kDriveReboot, Fault::kBusOff,
          Fault::kDaemonKill,     Fault::kCameraGone,  Fault::kPersonStanding,
          Fault::kFurnitureMoved, Fault::kDiskFull,    Fault::kReadOnly};
}

Result<FaultReport> RunFault(Fault fault, const std::string& world, uint64_t seed,
                             const FaultTrace& trace) {
  FaultReport rep;
  rep.fault = fault;
  rep.name = FaultName(fault);
  RobotOptions ro;
  ro.seed = seed;
  ro.people = 0;  // the fault alone decides what happens
  auto robot = RoamRobot::Create(world, ro);
  if (!robot.ok()) return robot.status();
  MissionOptions mo;
  mo.seed = seed;
  mo.lighting = Lighting::kDay;
  mo.target_timeout_s = 200;
  // Enough for a two-leg route; keeps each scenario short. The mapping faults refuse two node
  // additions, so they teach two more points to show mapping going on afterwards.
  const bool db_fault = fault == Fault::kDiskFull || fault == Fault::kReadOnly;
  mo.max_nodes = db_fault ? 6 : 4;
  auto mission = RoamMission::Create(std::move(*robot), mo);
  if (!mission.ok()) return mission.status();
  RoamMission& m = **mission;
  RoamRobot& r = m.robot();
  if (trace) {
    m.log = trace;
    m.verbose = true;
  }

  // Mapping faults: the map file refuses writes for the 2nd and 3rd node additions.
  int db_phase = 0;  // 0 before, 1 refusing, 2 lifted
  size_t failures_at_lift = 0;
  if (db_fault) {
    m.on_tick = [&](RoamMission& mm) {
      if (db_phase == 0 && mm.nodes().size() == 2) {
        // Disk full: the file may not grow past its current size (SQLITE_FULL on the next
        // insert). Read-only: the connection refuses every write (SQLITE_READONLY), as when the
        // file or its file system turns read-only under the daemon.
        if (fault == Fault::kDiskFull) {
          auto pages = mm.store().db().QueryInt("PRAGMA page_count");
          if (pages.ok())
            (void)mm.store().db().Exec("PRAGMA max_page_count=" + std::to_string(*pages));
        } else {
          (void)mm.store().db().Exec("PRAGMA query_only=1");
        }
        db_phase = 1;
      } else if (db_phase == 1 && mm.store_failures() >= 2) {
        if (fault == Fault::kDiskFull) {
          (void)mm.store().db().Exec("PRAGMA max_page_count=1073741823");
        } else {
          (void)mm.store().db().Exec("PRAGMA query_only=0");
        }
        failures_at_lift = static_cast<size_t>(mm.store_failures());
        db_phase = 2;
      }
    };
  }
  if (Status s = m.Teach(); !s.ok()) return s;
  m.on_tick = nullptr;
  rep.store_failures = m.store_failures();
  if (db_fault) {
    rep.note = "node additions refused: " + std::to_string(failures_at_lift) +
               ", mapping went on after the file could be written again";
  }

  if (fault == Fault::kFurnitureMoved) {
    // A 2 m tall cupboard 0.7 m beside the goal node, where it hides part of the node's view.
    const uint32_t goal = FarthestNode(m);
    const TaughtNode* g = m.node(goal);
    sim::Box box;
    box.height_m = 2.0;
    box.shape.half_x = 0.6;
    box.shape.half_y = 0.2;
    box.texture =
        r.world().boxes.empty() ? r.world().walls.front().base : r.world().boxes.front().texture;
    bool placed = false;
    for (int k = 0; k < 16 && !placed; ++k) {
      const double a = g->true_pose.heading_rad + k * M_PI / 8;
      box.shape.center = {g->true_pose.x_m + 0.8 * std::cos(a),
                          g->true_pose.y_m + 0.8 * std::sin(a)};
      box.shape.yaw_rad = a + M_PI / 2;
      sim::World probe = r.world();
      probe.boxes.push_back(box);
      bool clear = probe.Clearance({g->true_pose.x_m, g->true_pose.y_m}) > 0.45;
      for (const auto& [ea, eb] : m.edges()) {
        const TaughtNode* na = m.node(ea);
        const TaughtNode* nb = m.node(eb);
        if (na && nb &&
            !probe.SegmentClear({na->true_pose.x_m, na->true_pose.y_m},
                                {nb->true_pose.x_m, nb->true_pose.y_m}, 0.3))
          clear = false;
      }
      if (clear) placed = true;
    }
    if (!placed)
      return Status(EINVAL, "faults: no place for the cupboard near node " + std::to_string(goal));
    r.AddBox(box);
    const TargetResult t = m.RunTarget(goal);
    rep.reached = t.reached;
    rep.relocalizations = t.relocalizations;
    rep.final_error_cm = t.error_cm;
    rep.recover_s = t.reached ? t.end_s - t.start_s : -1;
    rep.note = "outcome " + t.outcome + ", homing failures " + std::to_string(t.relocalizations);
  } else if (!db_fault) {
    const uint32_t goal = FarthestNode(m);
    double t_fault = -1, t_end = -1;
    bool injected = false, ended = false;
    unsigned trace_ticks = 0;
    const double duration = fault == Fault::kCameraGone       ? 2.0
                            : fault == Fault::kPersonStanding ? 30.0
                            : fault == Fault::kBusOff         ? 0.5
                            : fault == Fault::kDaemonKill     ? 2.0
                                                              : 0.0;
    m.on_tick = [&](RoamMission& mm) {
      const double now = r.sim_seconds();
      const sm::State& s = mm.state();
      if (!injected) {
        const bool mid_edge = s.mode == sm::Mode::kNavigating &&
                              s.phase == sm::Phase::kGeneralPositioning &&
                              s.phase_elapsed_s > 2.0 && r.true_speed_mps() > 0.1;
        const bool homing = s.mode == sm::Mode::kNavigating &&
                            s.phase == sm::Phase::kPoseStabilization && !Stopped(r);
        const bool trigger = fault == Fault::kCameraGone ? homing : mid_edge;
        if (!trigger) return;
        injected = true;
        t_fault = now;
        switch (fault) {
          case Fault::kDriveFault:
            r.left_drive().inject_fault(0x2310, r.now());
            break;
          case Fault::kDriveReboot:
            r.right_drive().reboot(r.now());
            break;
          case Fault::kBusOff:
            r.master_bus().set_down(true);
            r.master_bus().inject_error(ErrorFrame(CAN_ERR_BUSOFF));
            break;
          case Fault::kDaemonKill:
            r.set_master_alive(false);
            break;
          case Fault::kCameraGone:
            r.set_camera_down(true);
            break;
          case Fault::kPersonStanding: {
            const auto p = r.true_pose();
            r.set_standing_people(
                {{p.x_m + 0.9 * std::cos(p.heading_rad), p.y_m + 0.9 * std::sin(p.heading_rad)}});
            break;
          }
          default:
            break;
        }
        return;
      }
      if (rep.stop_s < 0 && Stopped(r)) rep.stop_s = now - t_fault;
      if (rep.hold_s < 0 && r.motor_state().stop_reasons != 0) rep.hold_s = now - t_fault;
      if (trace && now - t_fault <= 3.0 && ++trace_ticks % 50 == 1) {
        char line[160];
        std::snprintf(line, sizeof line,
                      "    +%6.3f s  v %+.3f m/s  w %+.3f rad/s  stop 0x%04x  %s", now - t_fault,
                      r.true_speed_mps(), r.true_turn_radps(), r.motor_state().stop_reasons,
                      sm::ModeName(s.mode));
        trace(line);
      }
      if (fault == Fault::kDaemonKill && !r.master_alive() && now - t_fault >= duration)
        mm.AbortTarget();
      if (!ended && now - t_fault >= duration) {
        ended = true;
        t_end = now;
        switch (fault) {
          case Fault::kBusOff:
            r.master_bus().set_down(false);
            r.master_bus().inject_error(ErrorFrame(CAN_ERR_RESTARTED));
            break;
          case Fault::kCameraGone:
            r.set_camera_down(false);
            break;
          case Fault::kPersonStanding:
            r.set_standing_people({});
            break;
          default:
            break;
        }
      }
    };
    TargetResult t = m.RunTarget(goal);
    if (fault == Fault::kDaemonKill && injected) {
      // The first run ended with the daemon dead (the goal cannot be reached without it). Let
      // the 2 s pass, restart it as systemd would, and send the same goal again.
      while (r.sim_seconds() - t_fault < duration) m.RunFor(0.1);
      m.on_tick = [&](RoamMission&) {};
      t_end = r.sim_seconds();
      if (Status s = m.RestartDaemon(); !s.ok()) return s;
      t = m.RunTarget(goal);
    }
    m.on_tick = nullptr;
    if (!injected)
      return Status(EIO, std::string("faults: the trigger for ") + rep.name + " never came");
    rep.reached = t.reached;
    rep.final_error_cm = t.error_cm;
    rep.relocalizations = t.relocalizations;
    if (t.reached) rep.recover_s = t.end_s - (t_end >= 0 ? t_end : t_fault);
    rep.note = "outcome " + t.outcome;
    if (fault == Fault::kPersonStanding && rep.stop_s < 0) rep.note += " (went around)";
  }
  rep.nodes_acked = static_cast<int>(m.nodes().size());
  auto count = m.store().CountNodes();
  rep.nodes_on_disk = count.ok() ? static_cast<int>(*count) : -1;
  rep.integrity_ok = m.store().CheckIntegrity().ok();
  rep.collisions = r.collisions() + r.people_contacts();
  return rep;
}

}  // namespace omninav::roam
