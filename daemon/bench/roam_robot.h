// RoamRobot: the simulated robot for `omninav-bench roam` and the tests in tests/sim, composed of
// the project's real modules and run single-threaded in lockstep on a SimClock.
//
// Why lockstep and not the daemon: when this was written the daemon's runtime (daemon/runtime)
// was a skeleton without a simulation mode, so the bench composes the same parts the daemon
// wires, in the same order a control cycle uses them:
//   * CAN: DiffDriveMaster (CiA 402 master) <-> in-process bus (behind a FaultyCanBus, so tests
//     can take the bus off) <-> two SimDrive wheel drives with their WheelPlants, on CanLockstep
//     at a 1 ms tick. The robot's true pose is integrated from the plants' ground travel, so
//     slip, ramps, quick stops and heartbeat-consumer stops move (or stop) the true robot.
//   * Omni camera: OmniRenderer (people, day/night light) -> Unwrapper -> FeatureExtractor (SIFT).
//   * Stereo: StereoRenderer's true depth -> disparity -> StereoObstacleMapper (the real
//     odometry-frame grid and snapshot). SGBM itself is skipped for speed; nav/obstacle tests it.
// The state machine, homing, matching and planning live in RoamMission (roam_mission.h).
//
// Thread-safety: one thread.
#pragma once

#include <cmath>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "drivers/base/clock.h"
#include "drivers/can/faulty_bus.h"
#include "drivers/can/in_process_bus.h"
#include "drivers/motor/diff_drive_master.h"
#include "drivers/sim/drive/can_lockstep.h"
#include "drivers/sim/drive/sim_drive.h"
#include "drivers/sim/omni_renderer.h"
#include "drivers/sim/people.h"
#include "drivers/sim/stereo_renderer.h"
#include "drivers/sim/world.h"
#include "nav/obstacle/path_queries.h"
#include "nav/obstacle/stereo_obstacles.h"
#include "nav/vision/feature_extractor.h"
#include "nav/vision/panorama.h"

namespace omninav::roam {

struct RobotOptions {
  int people = -1;              // -1: the world's count
  uint64_t seed = 1;            // people, sensor noise, wheel slip
  double slip_fraction = 0.01;  // ground travel 1% short of the wheel rotation (odometry error)
  double camera_period_s = 0.2;
  double stereo_period_s = 0.25;  // 4 fps, as etc/omninav-sim.toml (the robot: 10; --stereo-fps)
  double robot_radius_m = 0.25;
};

class RoamRobot {
 public:
  // Fails (clear message) on a bad world or options.
  static Result<std::unique_ptr<RoamRobot>> Create(const std::string& world_path,
                                                   const RobotOptions& options);

  const sim::World& world() const { return world_; }
  const RobotOptions& options() const { return opt_; }
  Timestamp now() const { return clock_.now(); }
  double sim_seconds() const { return ToSeconds(clock_.now() - t0_); }

  // Brings the drives up (NMT, SDO, enable ladder). False if they do not come up in `limit`.
  bool BringUp(Duration limit = std::chrono::seconds(3));
  // Newest wheel command (m/s, rad/s), from the control step; re-sent every tick so the deadman
  // sees a live controller.
  void Command(double v_mps, double w_radps);
  // Advances one CAN tick (1 ms) and the true pose.
  void Tick();

  motor::MotorState motor_state() const { return master_->state(); }
  motor::Odometry odometry() const { return master_->odometry(); }
  sim::Pose2D true_pose() const { return pose_; }
  double true_speed_mps() const { return true_v_; }
  double true_turn_radps() const { return true_w_; }
  std::vector<sim::PersonState> people() { return people_.At(sim_seconds()); }
  // Static (walls, boxes) and people collisions the robot drove into since the start. A
  // contact with a person starts when the two discs first overlap, whichever moved. The walkers
  // are blind (their schedules ignore the robot), so who caused it is decided from the motion:
  // the robot did when it was moving toward the person at kRobotCausedMps or more at that moment
  // and either the person was ahead (within kAheadRad of the heading, where the stereo head
  // looks and the robot must stop) or, over the last kJudgeWindowS, the robot's own motion
  // closed at least as much of the gap as the person's did (GapClosedBy). A walker who came in
  // from the side or from behind, or walked into a standing or creeping robot (homing settles
  // at a few mm/s), is counted apart, in people_touches().
  //
  // Why a window and not the velocities at the moment of overlap (the rule of sessions 11-18,
  // still counted in people_contacts_instant()): a walker who overtakes the robot and cuts in
  // beside it, or crosses its path diagonally from behind, moves almost tangentially when the
  // discs meet, or has just stopped there, so at that moment the robot's radial speed is the
  // larger and the instant rule blamed the robot. Five of the 7 contacts of session 18's roams
  // that it blamed on the robot were such walkers (the walkers' schedules replayed, the robot's
  // path from the log): 1 s before, each was 85-110 deg off the heading, beside or behind, and
  // closed 0.2-0.4 m of the gap while the robot closed under 0.1 m or opened it. The other two
  // walked through the standing robot and stopped just clear of it, and the robot drove off
  // into them: those stay the robot's (the side look before driving off answers them).
  // people_contacts_moving() applies the rule used before session 11: the robot moving toward
  // the person at kRobotCausedMps, whoever closed the gap.
  static constexpr double kRobotCausedMps = 0.05;
  static constexpr double kAheadRad = 30.0 * M_PI / 180.0;
  static constexpr double kJudgeWindowS = 1.0;
  // How much of the gap between the robot and a person each one's motion closed, from (r0, p0)
  // to (r1, p1): the change in distance split symmetrically (the mean over both orders of
  // applying the two motions), so robot_m + person_m = |p0 - r0| - |p1 - r1|. Negative: opened.
  struct GapClosed {
    double robot_m = 0, person_m = 0;
  };
  static GapClosed GapClosedBy(sim::Vec2 r0, sim::Vec2 r1, sim::Vec2 p0, sim::Vec2 p1);
  static bool RobotCaused(double robot_toward_mps, const GapClosed& closed, double bearing_rad) {
    return robot_toward_mps >= kRobotCausedMps &&
           (std::fabs(bearing_rad) <= kAheadRad || closed.robot_m >= closed.person_m);
  }
  // The rule of sessions 11-18, from the velocities at the moment of overlap.
  static bool RobotCausedInstant(double robot_toward_mps, double person_toward_mps,
                                 double bearing_rad) {
    return robot_toward_mps >= kRobotCausedMps &&
           (std::fabs(bearing_rad) <= kAheadRad || robot_toward_mps >= person_toward_mps);
  }
  int collisions() const { return collisions_; }
  int people_contacts() const { return people_contacts_; }
  int people_touches() const { return people_touches_; }
  int people_contacts_moving() const { return people_contacts_moving_; }
  int people_contacts_instant() const { return people_contacts_instant_; }
  // Each counted contact, for the log (why it happened matters more than how many).
  struct Contact {
    double t_s = 0;
    bool person = false;
    double x_m = 0, y_m = 0;  // robot
    double robot_speed_mps = 0;
    double toward_mps = 0;         // the robot's speed toward the person
    double person_toward_mps = 0;  // the person's speed toward the robot (walkers: 0.1 s diff)
    double bearing_rad = 0;        // the person's bearing in the robot frame (0 = straight ahead)
    bool robot_caused = false;     // RobotCaused(); walls and boxes always
    // What the robot knew: occupied grid cells within the person's radius + 5 cm of the person
    // (the grid's odometry frame, placed through the robot's own pose) and the head's last pan.
    int grid_cells = 0;
    int moving_cells = 0;  // of those, moving (obstacle::GridParams::moving_window_s)
    double pan_rad = 0;
    bool robot_caused_instant = false;  // RobotCausedInstant()
    GapClosed closed;                   // over the last kJudgeWindowS
    double bearing_before_rad = 0;      // the person's bearing kJudgeWindowS earlier
  };
  const std::vector<Contact>& contacts() const { return contacts_; }

  void set_light(const std::string& light) { light_ = light; }
  const std::string& light() const { return light_; }

  // One omni frame at the true pose -> SIFT features of its panorama. `panorama` gets the
  // unwrapped image when not null.
  Result<FeatureSet> CaptureFeatures(cv::Mat* panorama = nullptr);
  // One stereo frame folded into the obstacle grid (odometry frame).
  Status CaptureStereo(double pan_rad);
  obstacle::ObstacleSnapshot obstacles() const { return mapper_->Snapshot(); }

  // Faults and world changes (tests, fault runs).
  sim::SimDrive& left_drive() { return left_; }
  sim::SimDrive& right_drive() { return right_; }
  can::FaultyCanBus& master_bus() { return master_bus_; }
  can::InProcessCanNetwork& network() { return net_; }
  void set_master_alive(bool alive) { master_alive_ = alive; }  // false: the daemon "dies"
  // A new master process (the daemon restarted by systemd): fresh odometry, bring-up again.
  bool RestartMaster();
  bool master_alive() const { return master_alive_; }
  // While down, CaptureFeatures fails (-ENODEV, as a V4L2 camera that went away).
  void set_camera_down(bool down) { camera_down_ = down; }
  // Extra people at fixed places (a person standing in the way), added to the walkers.
  void set_standing_people(std::vector<sim::Vec2> at) { standing_ = std::move(at); }
  // Furniture moved: a box added to the world (renderers and collisions see it).
  void AddBox(const sim::Box& box);
  sim::World& mutable_world() { return world_; }

 private:
  RoamRobot(sim::World world, const RobotOptions& options);
  std::vector<sim::PersonState> AllPeople();
  void IntegratePose();
  // Occupied cells of the obstacle grid within radius_m of world point `at` (see Contact).
  int GridCellsNear(sim::Vec2 at, double radius_m,
                    obstacle::CellKind kind = obstacle::CellKind::kOccupied) const;

  sim::World world_;
  RobotOptions opt_;
  SimClock clock_;
  Timestamp t0_;
  can::InProcessCanNetwork net_;
  std::unique_ptr<can::CanBus> master_endpoint_, left_bus_, right_bus_;
  can::FaultyCanBus master_bus_;
  sim::SimDrive left_, right_;
  std::unique_ptr<motor::DiffDriveMaster> master_;
  sim::CanLockstep loop_;
  bool master_alive_ = true;
  bool camera_down_ = false;
  double cmd_v_ = 0, cmd_w_ = 0;

  sim::PeopleSim people_;
  std::vector<sim::Vec2> standing_;
  std::string light_ = "day";
  std::unique_ptr<sim::OmniRenderer> omni_;
  std::unique_ptr<sim::StereoRenderer> stereo_;
  std::optional<Unwrapper> unwrapper_;
  std::optional<FeatureExtractor> extractor_;
  std::unique_ptr<obstacle::StereoObstacleMapper> mapper_;
  cv::Mat raw_, pano_;
  sim::StereoFrame stereo_frame_;
  cv::Mat disparity_;
  uint64_t frame_ = 0;
  double last_pan_rad_ = 0;
  uint64_t ticks_ = 0;

  sim::Pose2D pose_;
  double last_ground_l_ = 0, last_ground_r_ = 0;
  double true_v_ = 0, true_w_ = 0;
  int collisions_ = 0, people_contacts_ = 0, people_touches_ = 0, people_contacts_moving_ = 0;
  int people_contacts_instant_ = 0;
  // The true pose at each contact check, kJudgeWindowS and a little more (RobotCaused).
  std::deque<std::pair<double, sim::Pose2D>> track_;
  std::vector<Contact> contacts_;
  bool in_contact_ = false;
  std::vector<int> touching_ids_;  // people whose disc overlaps the robot's (contact counted)
};

}  // namespace omninav::roam
