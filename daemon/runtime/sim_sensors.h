// SimSensors: the simulated robot's cameras for omninavd's simulation mode — the omnidirectional
// camera (a FrameSource for the vision thread, rendered by drivers/sim OmniRenderer) and the stereo
// pair on its pan head (StereoRenderer's true depth -> disparity -> nav/obstacle's
// StereoObstacleMapper on the stereo thread -> Latest<ObstacleSnapshot>), with the world's walking
// people and its day/night light.
//
// Lockstep: the control thread calls BeforeStep(t) once per cycle with the plant's true pose at t.
// When a camera or stereo frame is due at t, it hands the pose to that thread, waits until the
// frame's results are published (both threads work in parallel), then waits until every started
// storage/planning request is answered (Perception::WaitIdle). A run is then a function of the
// seed, not of the machine's load. The renderers never see anything the robot could not: the true
// pose only places the cameras; the navigation code gets images and odometry.
//
// Thread-safety: BeforeStep() on the control thread; camera() on the vision thread; RunStereo()
// on the stereo thread; RequestStop() from any thread (it releases every waiter).
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include <opencv2/core/mat.hpp>

#include "daemon/config/config.h"
#include "daemon/runtime/motion.h"
#include "daemon/runtime/perception.h"
#include "drivers/camera/frame_source.h"
#include "drivers/sim/omni_renderer.h"
#include "drivers/sim/people.h"
#include "drivers/sim/robot_plant.h"
#include "drivers/sim/stereo_renderer.h"
#include "drivers/sim/world.h"
#include "nav/obstacle/stereo_obstacles.h"

namespace omninav {

// One frame request from the control thread to a sensor thread (a sequence-numbered slot: the
// control thread writes the fields, then publishes `seq`; the sensor thread publishes `done`).
struct SensorSlot {
  std::atomic<uint64_t> seq{0}, done{0};
  Timestamp t{0};
  sim::Pose2D pose;
  sm::Pose2 odom;
  double pan_rad = 0;
  // Sensor thread: waits for a request newer than `taken` (false: stopped).
  bool WaitRequest(uint64_t taken, const std::atomic<bool>& stop) const;
  void Finish(uint64_t n);
};

class SimSensors {
 public:
  static Result<std::unique_ptr<SimSensors>> Create(const sim::World& world, const Config& config,
                                                    Perception& p);
  ~SimSensors();

  // Control thread, lockstep (see above).
  void BeforeStep(Timestamp t, const TruthSample& truth);
  // The omni camera for the vision thread; FrameDone() after each frame's results (vision thread).
  FrameSource& camera();
  void FrameDone();
  // The light of the frame being processed (vision thread).
  std::string light() const;
  // Stereo thread body; returns after RequestStop().
  void RunStereo();
  void RequestStop();
  bool stereo_enabled() const { return stereo_enabled_; }

 private:
  class Camera;
  SimSensors(const sim::World& world, const Config& config, Perception& p);
  std::string LightAt(Timestamp t) const;

  const sim::World& world_;
  Config config_;
  Perception& p_;
  std::atomic<bool> stop_{false};
  bool stereo_enabled_ = true;
  // The simulated robot's body, which the cameras never see a person inside (SteppedAsideFrom).
  double robot_radius_m_ = sim::PlantOptions{}.robot_radius_m;
  Duration camera_period_, stereo_period_;
  Timestamp next_camera_{0}, next_stereo_{0};
  bool started_ = false;
  Timestamp t0_{0};
  SensorSlot camera_slot_, stereo_slot_;
  std::unique_ptr<Camera> camera_;
  // Stereo thread state.
  std::unique_ptr<sim::StereoRenderer> stereo_;
  std::unique_ptr<obstacle::StereoObstacleMapper> mapper_;
  std::unique_ptr<sim::PeopleSim> stereo_people_;
  sim::StereoFrame stereo_frame_;
  cv::Mat disparity_;
  uint64_t stereo_frames_ = 0;
};

}  // namespace omninav
