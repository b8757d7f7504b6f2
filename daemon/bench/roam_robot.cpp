#include "daemon/bench/roam_robot.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "daemon/services/sim_stereo_mount.h"

namespace omninav::roam {
namespace {

constexpr Duration kTick = std::chrono::milliseconds(1);

motor::DiffDriveOptions MasterOptions() {
  motor::DiffDriveOptions o;
  o.geometry.wheel_radius_m = 0.1;
  o.geometry.track_m = 0.5;
  o.geometry.counts_per_rev = 4096;
  o.geometry.invert_left = false;
  o.geometry.invert_right = true;
  return o;
}

sim::SimDriveOptions DriveOptions(uint8_t node, const RobotOptions& r, uint64_t salt) {
  sim::SimDriveOptions o;
  o.node_id = node;
  o.plant.slip_fraction = r.slip_fraction;
  o.plant.encoder_noise_counts = 0.5;
  o.plant.seed = r.seed * 7919 + salt;
  return o;
}

}  // namespace

RoamRobot::RoamRobot(sim::World world, const RobotOptions& options)
    : world_(std::move(world)),
      opt_(options),
      clock_(Timestamp{std::chrono::seconds(100)}),
      t0_(clock_.now()),
      net_(clock_),
      master_endpoint_(net_.connect("master")),
      left_bus_(net_.connect("left")),
      right_bus_(net_.connect("right")),
      master_bus_(*master_endpoint_, clock_),
      left_(*left_bus_, DriveOptions(1, options, 1), clock_.now()),
      right_(*right_bus_, DriveOptions(2, options, 2), clock_.now()),
      master_(std::make_unique<motor::DiffDriveMaster>(master_bus_, MasterOptions())),
      loop_(clock_, kTick),
      people_(world_, options.people, options.seed * 31 + world_.people.seed),
      pose_(world_.start) {
  loop_.add(
      [this](Timestamp now) {
        if (master_alive_) master_->step(now);
      },
      [this] { return master_alive_ ? master_->process_bus() : 0; });
  loop_.add(left_);
  loop_.add(right_);
}

Result<std::unique_ptr<RoamRobot>> RoamRobot::Create(const std::string& world_path,
                                                     const RobotOptions& options) {
  auto world = sim::LoadWorld(world_path);
  if (!world.ok()) return world.status();
  std::unique_ptr<RoamRobot> r(new RoamRobot(std::move(*world), options));
  r->omni_ = std::make_unique<sim::OmniRenderer>(r->world_, OmniCalibration{});
  r->stereo_ = std::make_unique<sim::StereoRenderer>(r->world_);
  auto un = Unwrapper::Create(OmniCalibration{});
  if (!un.ok()) return un.status();
  r->unwrapper_.emplace(std::move(*un));
  FeatureOptions fo;
  auto ex = FeatureExtractor::Create(fo);
  if (!ex.ok()) return ex.status();
  r->extractor_.emplace(std::move(*ex));
  const sim::StereoOptions& so = r->stereo_->options();
  obstacle::StereoObstacleParams sp;
  if (Status s = sp.Validate(); !s.ok()) return s;
  r->mapper_ = std::make_unique<obstacle::StereoObstacleMapper>(services::SimStereoCalibration(so),
                                                                services::SimStereoMount(so), sp);
  return r;
}

bool RoamRobot::BringUp(Duration limit) {
  if (!master_->start().ok()) return false;
  const Timestamp end = clock_.now() + limit;
  while (clock_.now() < end) {
    Command(0, 0);
    Tick();
    if (master_->state().stop_reasons == 0) return true;
  }
  return false;
}

bool RoamRobot::RestartMaster() {
  master_ = std::make_unique<motor::DiffDriveMaster>(master_bus_, MasterOptions());
  master_alive_ = true;
  // The new process drains whatever the bus queued for the dead one (a new socket starts empty).
  can::CanFrameEvent ev;
  while (master_bus_.receive(&ev) > 0) {
  }
  return BringUp();
}

void RoamRobot::Command(double v_mps, double w_radps) {
  cmd_v_ = v_mps;
  cmd_w_ = w_radps;
}

void RoamRobot::Tick() {
  if (master_alive_) {
    const auto& g = master_->options().geometry;
    const double half = g.track_m / 2;
    master_->set_wheel_velocities((cmd_v_ - cmd_w_ * half) / g.wheel_radius_m,
                                  (cmd_v_ + cmd_w_ * half) / g.wheel_radius_m, clock_.now());
  }
  loop_.tick();
  IntegratePose();
}

std::vector<sim::PersonState> RoamRobot::AllPeople() {
  std::vector<sim::PersonState> all = people_.At(sim_seconds());
  int id = 100;
  for (const sim::Vec2& p : standing_) all.push_back({p, id++});
  return all;
}

void RoamRobot::IntegratePose() {
  const auto& g = master_->options().geometry;
  const double gl = left_.plant().ground_travel_counts();
  const double gr = -right_.plant().ground_travel_counts();  // mirrored mounting
  const double dl = g.counts_to_rad(gl - last_ground_l_) * g.wheel_radius_m;
  const double dr = g.counts_to_rad(gr - last_ground_r_) * g.wheel_radius_m;
  last_ground_l_ = gl;
  last_ground_r_ = gr;
  const double ds = (dl + dr) / 2, dth = (dr - dl) / g.track_m;
  const double dt = ToSeconds(kTick);
  true_v_ = ds / dt;
  true_w_ = dth / dt;
  const double mid = pose_.heading_rad + dth / 2;
  sim::Pose2D next = pose_;
  next.x_m += ds * std::cos(mid);
  next.y_m += ds * std::sin(mid);
  next.heading_rad = std::remainder(pose_.heading_rad + dth, 2 * M_PI);
  // Contact with walls and boxes: the robot cannot pass through; a contact counts once until the
  // robot is clear again. Only motion that reduces the clearance is refused.
  const double r = opt_.robot_radius_m;
  const double c_now = world_.Clearance({pose_.x_m, pose_.y_m});
  const double c_next = world_.Clearance({next.x_m, next.y_m});
  if (c_next < r && c_next < c_now) {
    if (!in_contact_) {
      ++collisions_;
      Contact c;
      c.t_s = sim_seconds();
      c.x_m = pose_.x_m;
      c.y_m = pose_.y_m;
      c.robot_speed_mps = c.toward_mps = ds / dt;
      c.robot_caused = c.robot_caused_instant = true;
      contacts_.push_back(c);
    }
    in_contact_ = true;
    next.x_m = pose_.x_m;
    next.y_m = pose_.y_m;
  } else if (c_next >= r + 0.01) {
    in_contact_ = false;
  }
  pose_ = next;
  // People: a contact starts when a person's disc first overlaps the robot's, whichever of the
  // two moved, and is judged by the motion at that moment and over the last kJudgeWindowS
  // (RobotCaused). (Until session 11 a contact started only once the robot moved toward the
  // person, so a walker who walked into the robot from the side or behind was counted when the
  // robot, or the walker, came out in front.)
  if (++ticks_ % 10 == 0) {
    const double now = sim_seconds();
    track_.emplace_back(now, pose_);
    while (track_.size() > 2 && track_[1].first <= now - kJudgeWindowS) track_.pop_front();
    const double reach = r + world_.people.radius_m;
    std::vector<int> touching;
    std::vector<sim::PersonState> before;  // 0.1 s ago, for the walkers' own velocity
    std::vector<sim::PersonState> window;  // at the start of the judging window
    for (const sim::PersonState& p : AllPeople()) {
      const double dx = p.position.x - pose_.x_m, dy = p.position.y - pose_.y_m;
      const double d = std::hypot(dx, dy);
      if (d >= reach) continue;
      touching.push_back(p.id);
      if (std::find(touching_ids_.begin(), touching_ids_.end(), p.id) != touching_ids_.end())
        continue;  // this contact has been counted
      const double ux = d > 1e-9 ? dx / d : std::cos(pose_.heading_rad);
      const double uy = d > 1e-9 ? dy / d : std::sin(pose_.heading_rad);
      // The robot's velocity component toward the person's centre, and the person's toward the
      // robot's.
      const double toward_mps =
          (ds / dt) * (ux * std::cos(pose_.heading_rad) + uy * std::sin(pose_.heading_rad));
      double person_toward_mps = 0;
      if (before.empty()) before = people_.At(std::max(0.0, now - 0.1));
      for (const sim::PersonState& q : before) {
        if (q.id != p.id) continue;
        person_toward_mps =
            -((p.position.x - q.position.x) * ux + (p.position.y - q.position.y) * uy) / 0.1;
      }
      // Who closed the gap over the window: the robot's pose then (the newest tracked that is at
      // least kJudgeWindowS old, or the oldest early in a run) and the person's place then
      // (people standing by a fault stand still).
      const auto& [t0, r0] = track_.front();
      if (window.empty()) window = people_.At(t0);
      sim::Vec2 p0 = p.position;
      for (const sim::PersonState& q : window) {
        if (q.id == p.id) p0 = q.position;
      }
      const GapClosed closed =
          GapClosedBy({r0.x_m, r0.y_m}, {pose_.x_m, pose_.y_m}, p0, p.position);
      const double bearing_rad = std::remainder(std::atan2(uy, ux) - pose_.heading_rad, 2 * M_PI);
      const double bearing_before_rad =
          std::remainder(std::atan2(p0.y - r0.y_m, p0.x - r0.x_m) - r0.heading_rad, 2 * M_PI);
      const bool robot_caused = RobotCaused(toward_mps, closed, bearing_rad);
      const bool instant = RobotCausedInstant(toward_mps, person_toward_mps, bearing_rad);
      if (robot_caused) {
        ++people_contacts_;
      } else {
        ++people_touches_;
      }
      if (instant) ++people_contacts_instant_;
      if (toward_mps >= kRobotCausedMps) ++people_contacts_moving_;
      Contact c;
      c.t_s = now;
      c.person = true;
      c.x_m = pose_.x_m;
      c.y_m = pose_.y_m;
      c.robot_speed_mps = ds / dt;
      c.toward_mps = toward_mps;
      c.person_toward_mps = person_toward_mps;
      c.bearing_rad = bearing_rad;
      c.robot_caused = robot_caused;
      c.grid_cells = GridCellsNear(p.position, world_.people.radius_m + 0.05);
      c.moving_cells =
          GridCellsNear(p.position, world_.people.radius_m + 0.05, obstacle::CellKind::kMoving);
      c.pan_rad = last_pan_rad_;
      c.robot_caused_instant = instant;
      c.closed = closed;
      c.bearing_before_rad = bearing_before_rad;
      contacts_.push_back(c);
    }
    touching_ids_ = std::move(touching);
  }
}

RoamRobot::GapClosed RoamRobot::GapClosedBy(sim::Vec2 r0, sim::Vec2 r1, sim::Vec2 p0,
                                            sim::Vec2 p1) {
  const auto dist = [](sim::Vec2 a, sim::Vec2 b) { return std::hypot(b.x - a.x, b.y - a.y); };
  GapClosed g;
  g.robot_m = 0.5 * ((dist(r0, p0) - dist(r1, p0)) + (dist(r0, p1) - dist(r1, p1)));
  g.person_m = 0.5 * ((dist(r0, p0) - dist(r0, p1)) + (dist(r1, p0) - dist(r1, p1)));
  return g;
}

Result<FeatureSet> RoamRobot::CaptureFeatures(cv::Mat* panorama) {
  if (camera_down_) return Status(ENODEV, "omni camera: device gone");
  sim::SceneState scene;
  scene.light = light_;
  scene.people = sim::SteppedAsideFrom(AllPeople(), {pose_.x_m, pose_.y_m}, opt_.robot_radius_m,
                                       world_.people.radius_m);
  scene.noise_seed = opt_.seed * 1000003 + frame_++;
  if (Status s = omni_->Render(pose_, scene, raw_); !s.ok()) return s;
  if (Status s = unwrapper_->Unwrap(raw_, pano_); !s.ok()) return s;
  // Automatic gain, as the camera's auto-exposure would do: a dark panorama (night) is brought up
  // toward mid grey (gain 1..4), so it keeps the contrast SIFT needs; day frames are left alone.
  // Sensor noise is amplified with the signal, as in a real camera.
  const double mean = cv::mean(pano_)[0];
  const double gain = std::clamp(110.0 / std::max(mean, 1.0), 1.0, 4.0);
  if (std::fabs(gain - 1.0) > 0.05) pano_.convertTo(pano_, -1, gain, 0.0);
  if (panorama != nullptr) pano_.copyTo(*panorama);
  return extractor_->Extract(pano_, unwrapper_->geometry());
}

int RoamRobot::GridCellsNear(sim::Vec2 at, double radius_m, obstacle::CellKind kind) const {
  // World -> robot frame (true pose) -> odometry frame (the robot's own pose estimate).
  const double wx = at.x - pose_.x_m, wy = at.y - pose_.y_m;
  const double c = std::cos(pose_.heading_rad), s = std::sin(pose_.heading_rad);
  const double rx = c * wx + s * wy, ry = -s * wx + c * wy;
  const motor::Odometry od = master_->odometry();
  const double ox = od.x_m + std::cos(od.theta_rad) * rx - std::sin(od.theta_rad) * ry;
  const double oy = od.y_m + std::sin(od.theta_rad) * rx + std::cos(od.theta_rad) * ry;
  return obstacle::OccupiedCellsInDisc(mapper_->Snapshot(), ox, oy, radius_m,
                                       std::numeric_limits<int>::max(), kind);
}

Status RoamRobot::CaptureStereo(double pan_rad) {
  last_pan_rad_ = pan_rad;
  sim::SceneState scene;
  scene.light = light_;
  scene.people = sim::SteppedAsideFrom(AllPeople(), {pose_.x_m, pose_.y_m}, opt_.robot_radius_m,
                                       world_.people.radius_m);
  scene.noise_seed = opt_.seed * 2000003 + frame_++;
  if (Status s = stereo_->Render(pose_, pan_rad, scene, stereo_frame_); !s.ok()) return s;
  const auto& so = stereo_->options();
  services::SimDisparityAsSgbm(stereo_frame_.left_depth_m, so.intrinsics.fx_px * so.baseline_m,
                               mapper_->params().disparity, disparity_);
  const motor::Odometry od = master_->odometry();
  const obstacle::Pose2 odom{od.x_m, od.y_m, od.theta_rad};
  return mapper_->ProcessDisparity(disparity_, {pan_rad, so.tilt_rad}, odom, clock_.now());
}

void RoamRobot::AddBox(const sim::Box& box) {
  world_.boxes.push_back(box);
  // The renderers keep references into the world; rebuild them so they see the new box.
  omni_ = std::make_unique<sim::OmniRenderer>(world_, OmniCalibration{});
  stereo_ = std::make_unique<sim::StereoRenderer>(world_);
}

}  // namespace omninav::roam
