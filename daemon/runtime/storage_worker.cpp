#include "daemon/runtime/storage_worker.h"

#include <poll.h>

#include "daemon/services/route_planner.h"
#include "drivers/base/log.h"

namespace omninav {
namespace {
constexpr const char* kLog = "storage";
}

Status StorageWorker::Open(const std::string& db_path) {
  storage::MapStoreOptions o;
  o.create_if_missing = true;
  auto s = storage::MapStore::Open(db_path, o);
  if (!s.ok()) return Status(s.status().code(), "map " + db_path + ": " + s.status().message());
  store_.emplace(std::move(*s));
  auto g = services::LoadGraph(*store_);
  if (!g.ok()) return Status(g.status().code(), "map " + db_path + ": " + g.status().message());
  auto snap = std::make_shared<CatalogSnapshot>();
  snap->graph = std::move(*g);
  snap->views = services::ViewsOf(snap->graph.nodes);
  snap_ = snap;
  catalog_.Publish(snap_);
  OMNI_INFO(kLog, "map %s: %zu nodes, %zu edges", db_path.c_str(), snap_->graph.nodes.size(),
            snap_->graph.edges.size());
  return Status::Ok();
}

void StorageWorker::Republish(uint32_t newest) {
  // Reload from the file: what the catalog shows is what is committed.
  auto g = services::LoadGraph(*store_);
  if (!g.ok()) {
    OMNI_ERR(kLog, "reloading the map: %s", g.status().ToString().c_str());
    return;
  }
  auto snap = std::make_shared<CatalogSnapshot>();
  snap->graph = std::move(*g);
  snap->views = services::ViewsOf(snap->graph.nodes);
  snap->newest = newest;
  snap->version = snap_->version + 1;
  snap_ = snap;
  catalog_.Publish(snap_);
}

void StorageWorker::Plan(const sm::Effect& e) {
  sm::Command c;
  c.kind = sm::CommandKind::kRoute;
  c.route = services::AnswerPlanRequest(e, snap_->views, snap_->graph.edges);
  if (!c.route.found && e.node == sm::kNoNode) {
    OMNI_WARN(kLog, "no route to node %u from a node near (%.2f, %.2f)", e.other_node, e.pose.x_m,
              e.pose.y_m);
  } else if (!c.route.found) {
    OMNI_WARN(kLog, "no route from node %u to node %u", e.node, e.other_node);
  } else if (e.node == sm::kNoNode) {
    OMNI_NOTICE(kLog, "lost: driving on odometry to node %u, then on to node %u",
                c.route.start_node, e.other_node);
  }
  if (!p_.answers.try_enqueue(c)) OMNI_ERR(kLog, "answer queue full; the plan times out");
}

void StorageWorker::Handle(StorageJob& job) {
  if (job.kind == StorageJob::Kind::kStore) {
    const Result<uint32_t> id = services::StoreNode(*store_, job.effect, job.capture);
    if (id.ok()) {
      OMNI_INFO(kLog, "node %u stored at (%.2f, %.2f, %.0f deg), %zu features", *id,
                job.effect.pose.x_m, job.effect.pose.y_m, job.effect.pose.theta_rad * 57.29578,
                job.capture.features.size());
      Republish(*id);
    } else {
      failures_.fetch_add(1);
      OMNI_ERR(kLog, "node store failed: %s", id.status().ToString().c_str());
      // The vision thread waits for a new catalog version before it scores the newest node from
      // its validation view; publish one (same newest node) so a refused store does not leave
      // the previous node unscored.
      Republish(snap_->newest);
    }
    if (!p_.answers.try_enqueue(services::NodeStoredCommand(job.effect.request_id, id)))
      OMNI_ERR(kLog, "answer queue full; the store times out");
  } else {
    const services::ScoredNode s = services::ScoreNode(*store_, job.node, job.observation);
    if (!s.write.ok()) OMNI_ERR(kLog, "score of node %u: %s", job.node, s.write.ToString().c_str());
    Republish(snap_->newest);
  }
}

void StorageWorker::Run() {
  pollfd pfd{p_.storage_wake.fd(), POLLIN, 0};
  while (!stop_.load(std::memory_order_acquire)) {
    bool worked = false;
    sm::Effect e;
    while (p_.to_storage.try_dequeue(e)) {
      if (e.kind == sm::EffectKind::kPlanRoute) Plan(e);
      p_.Finished();
      worked = true;
    }
    StorageJob job;
    while (p_.storage_jobs.try_dequeue(job)) {
      Handle(job);
      p_.Finished();
      worked = true;
    }
    if (worked) continue;
    ::poll(&pfd, 1, 200);
    p_.storage_wake.Drain();
  }
}

}  // namespace omninav
