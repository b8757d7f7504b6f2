#include "daemon/runtime/vision_worker.h"

#include <cmath>
#include <thread>

#include "daemon/services/localize.h"
#include "drivers/base/log.h"

namespace omninav {
namespace {
constexpr const char* kLog = "vision";
}

void VisionWorker::Run() {
  // A camera that is not there yet (unplugged, its driver loading, a loopback writer not
  // started) is retried: the daemon runs blind (homing holds) until it appears.
  for (Status s = source_.start(); !s.ok(); s = source_.start()) {
    static LogCounter absent;
    if (absent.first())
      OMNI_ERR(kLog, "omni camera: %s; no visual observations (homing holds), retrying",
               s.ToString().c_str());
    for (int i = 0; i < 10; ++i) {  // a retry interval of 1 s that still stops promptly
      if (stop_.load(std::memory_order_acquire)) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  Frame frame;
  LogCounter errors;
  while (!stop_.load(std::memory_order_acquire)) {
    const Status s = source_.next(frame, std::chrono::milliseconds(200));
    if (s.code() == ETIMEDOUT) continue;
    if (s.code() == ECANCELED) break;
    if (s.ok()) {
      Process(frame);
    } else if (errors.first()) {
      OMNI_WARN(kLog, "omni camera: %s", s.ToString().c_str());
    }
    // A lockstep camera waits for every frame it delivered, good or bad.
    if (opt_.frame_done) opt_.frame_done();
  }
  source_.stop();
}

void VisionWorker::Process(const Frame& frame) {
  double mean = 0;
  auto cur = features_.Extract(frame.image, &mean);
  frames_.fetch_add(1, std::memory_order_relaxed);
  sm::Effect e;
  while (p_.to_vision.try_dequeue(e)) {
    if (e.kind == sm::EffectKind::kStoreNode) stores_.push_back(e);
    if (e.kind == sm::EffectKind::kLocalize) localize_request_ = e.request_id;
  }
  if (!cur.ok()) return;  // the observation goes stale; the state machine holds
  const ControlView view = p_.view.read().value_or(ControlView{});
  const std::shared_ptr<const CatalogSnapshot> snap = catalog_.Get();

  for (const sm::Effect& se : stores_) {
    StorageJob job;
    job.kind = StorageJob::Kind::kStore;
    job.effect = se;
    job.capture.features = *cur;
    job.capture.lighting = opt_.light_name ? opt_.light_name() : "";
    job.capture.mean_intensity = mean;
    p_.Started();
    if (!p_.storage_jobs.enqueue(std::move(job))) p_.Finished();
    p_.storage_wake.Notify();
    score_pending_ = true;
    score_after_version_ = snap->version;
    score_from_ = view.odom;
  }
  stores_.clear();

  if (localize_request_ != 0) {
    p_.localization.write(
        services::LocalizeView(localize_request_, *cur, snap->views, snap->graph.edges));
    localize_request_ = 0;
  }

  status_.stamp = frame.stamp;
  status_.frames = frames();
  status_.matches = -1;
  const uint32_t target = view.vision_target_node;
  if (target != sm::kNoNode) {
    if (const services::LoadedNode* n = snap->Find(target)) {
      const services::Observation o = services::Observe(*cur, n->features);
      p_.visual.write(services::ToVisualInput(o, target, frame.stamp, n->score_matches));
      status_.matches = o.positive;
      if (target != logged_target_) {
        OMNI_INFO(kLog, "matching node %u (%zu stored features): %d positive of %zu current",
                  target, n->features.size(), o.positive, cur->size());
        logged_target_ = target;
      }
    }
  }

  if (score_pending_ && snap->version > score_after_version_ && snap->newest != sm::kNoNode &&
      std::hypot(view.odom.x_m - score_from_.x_m, view.odom.y_m - score_from_.y_m) >=
          opt_.score_distance_m) {
    if (const services::LoadedNode* n = snap->Find(snap->newest)) {
      StorageJob job;
      job.kind = StorageJob::Kind::kScore;
      job.node = n->id;
      job.observation = services::Observe(*cur, n->features);
      const WaypointScore ws = ScoreWaypoint(job.observation.bearings);
      status_.scored_node = n->id;
      status_.score = ws.entropy;
      status_.score_threshold = ws.threshold;
      status_.score_ok = ws.acceptable;
      status_.score_matches = job.observation.positive;
      OMNI_NOTICE(kLog, "node %u waypoint score %.2f (threshold %.2f, %d matches)%s", n->id,
                  ws.entropy, ws.threshold, job.observation.positive,
                  ws.acceptable ? "" : ": POOR WAYPOINT, features from too few directions");
      p_.Started();
      if (!p_.storage_jobs.enqueue(std::move(job))) p_.Finished();
      p_.storage_wake.Notify();
    }
    score_pending_ = false;
  }
  p_.vision_busy.store(score_pending_, std::memory_order_release);
  p_.vision_status.write(status_);
}

}  // namespace omninav
