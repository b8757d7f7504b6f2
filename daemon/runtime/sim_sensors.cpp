#include "daemon/runtime/sim_sensors.h"

#include <cmath>

#include <opencv2/core.hpp>

#include "daemon/services/sim_stereo_mount.h"
#include "drivers/base/log.h"

namespace omninav {
namespace {
constexpr const char* kLog = "sim";

}  // namespace

bool SensorSlot::WaitRequest(uint64_t taken, const std::atomic<bool>& stop) const {
  for (;;) {
    const uint64_t s = seq.load(std::memory_order_acquire);
    if (stop.load(std::memory_order_acquire)) return false;
    if (s != taken) return true;
    seq.wait(s, std::memory_order_acquire);
  }
}

void SensorSlot::Finish(uint64_t n) {
  done.store(n, std::memory_order_release);
  done.notify_all();
}

// The rendered omni camera as a FrameSource: next() returns the frame the control thread asked
// for (at its time and true pose).
class SimSensors::Camera final : public FrameSource {
 public:
  Camera(SimSensors& s)
      : s_(s),
        renderer_(s.world_, s.config_.camera.omni),
        people_(s.world_, s.config_.sim.people, s.world_.people.seed + s.config_.sim.seed * 31) {}
  Status start() override { return Status::Ok(); }
  void stop() override {}
  Status next(Frame& out, Duration timeout) override {
    (void)timeout;  // lockstep: the next frame comes when the control thread asks for it
    if (!s_.camera_slot_.WaitRequest(taken_, s_.stop_)) return Status(ECANCELED, "stopped");
    taken_ = s_.camera_slot_.seq.load(std::memory_order_acquire);
    const SensorSlot& r = s_.camera_slot_;
    sim::SceneState scene;
    light_ = s_.LightAt(r.t);
    scene.light = light_;
    scene.people =
        sim::SteppedAsideFrom(people_.At(ToSeconds(r.t - s_.t0_)), {r.pose.x_m, r.pose.y_m},
                              s_.robot_radius_m_, s_.world_.people.radius_m);
    scene.noise_seed = s_.config_.sim.seed * 1000003 + taken_;
    out.stamp = r.t;
    out.sequence = taken_;
    return renderer_.Render(r.pose, scene, out.image);
  }
  uint64_t taken() const { return taken_; }
  const std::string& light() const { return light_; }

 private:
  SimSensors& s_;
  sim::OmniRenderer renderer_;
  sim::PeopleSim people_;
  uint64_t taken_ = 0;
  std::string light_ = "day";
};

SimSensors::SimSensors(const sim::World& world, const Config& config, Perception& p)
    : world_(world), config_(config), p_(p) {}

SimSensors::~SimSensors() {
  RequestStop();
}

Result<std::unique_ptr<SimSensors>> SimSensors::Create(const sim::World& world,
                                                       const Config& config, Perception& p) {
  std::unique_ptr<SimSensors> s(new SimSensors(world, config, p));
  s->camera_period_ = FromSeconds(1.0 / config.camera.fps);
  s->stereo_period_ = FromSeconds(1.0 / config.stereo.fps);
  s->stereo_enabled_ = config.stereo.enabled;
  s->camera_ = std::make_unique<Camera>(*s);
  if (s->stereo_enabled_) {
    s->stereo_ = std::make_unique<sim::StereoRenderer>(world);
    const sim::StereoOptions& so = s->stereo_->options();
    obstacle::StereoObstacleParams sp;
    sp.max_range_m = config.stereo.max_range_m;
    if (Status st = sp.Validate(); !st.ok()) return Status::Invalid("[stereo]: " + st.message());
    s->mapper_ = std::make_unique<obstacle::StereoObstacleMapper>(
        services::SimStereoCalibration(so), services::SimStereoMount(so), sp);
    s->stereo_people_ = std::make_unique<sim::PeopleSim>(world, config.sim.people,
                                                         world.people.seed + config.sim.seed * 31);
  }
  return s;
}

FrameSource& SimSensors::camera() {
  return *camera_;
}

void SimSensors::FrameDone() {
  camera_slot_.Finish(camera_->taken());
}

std::string SimSensors::light() const {
  return camera_->light();
}

std::string SimSensors::LightAt(Timestamp t) const {
  std::string want = "day";
  switch (config_.sim.lighting) {
    case SimConfig::Lighting::kDay:
      break;
    case SimConfig::Lighting::kNight:
      want = "night";
      break;
    case SimConfig::Lighting::kCycle: {
      const long k =
          static_cast<long>(std::floor(ToSeconds(t - t0_) / config_.sim.lighting_cycle_s));
      if (k % 2 == 1) want = "night";
      break;
    }
  }
  return world_.lights.count(want) ? want : "day";
}

void SimSensors::RequestStop() {
  stop_.store(true, std::memory_order_release);
  for (SensorSlot* s : {&camera_slot_, &stereo_slot_}) {
    s->seq.fetch_add(1, std::memory_order_acq_rel);
    s->seq.notify_all();
    s->done.store(~uint64_t{0}, std::memory_order_release);
    s->done.notify_all();
  }
}

void SimSensors::BeforeStep(Timestamp t, const TruthSample& truth) {
  if (stop_.load(std::memory_order_acquire)) return;
  if (!started_) {
    started_ = true;
    t0_ = t;
    next_camera_ = next_stereo_ = t;
  }
  const ControlView view = p_.view.read().value_or(ControlView{});
  const sim::Pose2D pose{truth.x_m, truth.y_m, truth.theta_rad};
  uint64_t cam = 0, st = 0;
  // The camera renders only when the vision thread has something to do with the frame.
  const bool vision_needed = view.vision_target_node != sm::kNoNode ||
                             p_.vision_busy.load(std::memory_order_acquire) ||
                             p_.to_vision.size_approx() > 0;
  const bool camera_due = t >= next_camera_;
  if (camera_due) next_camera_ += camera_period_;
  if (camera_due && vision_needed) {
    camera_slot_.t = t;
    camera_slot_.pose = pose;
    cam = camera_slot_.seq.load(std::memory_order_relaxed) + 1;
    camera_slot_.seq.store(cam, std::memory_order_release);
    camera_slot_.seq.notify_all();
  }
  if (stereo_enabled_ && t >= next_stereo_) {
    next_stereo_ += stereo_period_;
    stereo_slot_.t = t;
    stereo_slot_.pose = pose;
    stereo_slot_.odom = view.odom;
    stereo_slot_.pan_rad = view.pan_rad;
    st = stereo_slot_.seq.load(std::memory_order_relaxed) + 1;
    stereo_slot_.seq.store(st, std::memory_order_release);
    stereo_slot_.seq.notify_all();
  }
  for (auto [slot, n] : {std::pair{&camera_slot_, cam}, std::pair{&stereo_slot_, st}}) {
    if (n == 0) continue;
    for (uint64_t d = slot->done.load(std::memory_order_acquire); d < n;
         d = slot->done.load(std::memory_order_acquire))
      slot->done.wait(d, std::memory_order_acquire);
  }
  p_.WaitIdle();
}

void SimSensors::RunStereo() {
  uint64_t taken = 0;
  while (stereo_slot_.WaitRequest(taken, stop_)) {
    taken = stereo_slot_.seq.load(std::memory_order_acquire);
    const SensorSlot& r = stereo_slot_;
    sim::SceneState scene;
    scene.light = LightAt(r.t);
    scene.people =
        sim::SteppedAsideFrom(stereo_people_->At(ToSeconds(r.t - t0_)), {r.pose.x_m, r.pose.y_m},
                              robot_radius_m_, world_.people.radius_m);
    scene.noise_seed = config_.sim.seed * 2000003 + taken;
    Status s = stereo_->Render(r.pose, r.pan_rad, scene, stereo_frame_);
    if (s.ok()) {
      // The renderer's true depth as disparity, without what SGBM cannot match in the left
      // band (what it drops and what not: SimDisparityAsSgbm). SGBM on the rendered pair is what
      // the robot runs and nav/obstacle tests, skipped here for speed as the roam bench does.
      const auto& so = stereo_->options();
      services::SimDisparityAsSgbm(stereo_frame_.left_depth_m, so.intrinsics.fx_px * so.baseline_m,
                                   mapper_->params().disparity, disparity_);
      s = mapper_->ProcessDisparity(disparity_, {r.pan_rad, so.tilt_rad}, r.odom, r.t);
    }
    if (s.ok()) {
      p_.obstacles.write(mapper_->Snapshot());
      ++stereo_frames_;
    } else {
      static LogCounter failed;
      if (failed.first()) OMNI_WARN(kLog, "stereo frame: %s", s.ToString().c_str());
    }
    stereo_slot_.Finish(taken);
  }
}

}  // namespace omninav
