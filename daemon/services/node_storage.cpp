#include "daemon/services/node_storage.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>

namespace omninav::services {

namespace {

// Whether the drive to the new node (e: its pose, and the path driven since the previous node at
// `a`) went straight through `x`: x lies within pass_radius_m of the segment a -> e.pose,
// strictly between its ends (a node beside either end is the proximity rule's), and the path
// was no longer than the segment by more than pass_max_detour (else it was not that segment).
template <typename PoseA, typename PoseX>
bool PassedThrough(const PoseA& a, const sm::Effect& e, const PoseX& x, const StoreNodeOptions& o) {
  const sm::Pose2& b = e.pose;
  const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
  const double len2 = dx * dx + dy * dy;
  if (o.pass_radius_m <= 0 || len2 <= 0) return false;
  if (e.travelled_m > std::sqrt(len2) * (1 + o.pass_max_detour) + o.pass_radius_m) return false;
  const double t = ((x.x_m - a.x_m) * dx + (x.y_m - a.y_m) * dy) / len2;
  if (t <= 0 || t >= 1) return false;
  return std::hypot(a.x_m + t * dx - x.x_m, a.y_m + t * dy - x.y_m) <= o.pass_radius_m;
}

}  // namespace

Result<uint32_t> StoreNode(storage::MapStore& store, const sm::Effect& e,
                           const NodeCapture& capture, const StoreNodeOptions& options) {
  // A node must be able to pass Eq. 3's match floor one day; a view with fewer features than that
  // (the camera in the dark, a bare wall, a person over the lens) would only ever mislead
  // localization, so it is refused and nothing is written.
  if (capture.features.size() < kMinNodeFeatures)
    return Status(ENODATA, "the view has " + std::to_string(capture.features.size()) +
                               " features, fewer than the " + std::to_string(kMinNodeFeatures) +
                               " a node needs");
  storage::NodeRecord rec;
  rec.name = std::string(e.name, strnlen(e.name, sizeof(e.name)));
  rec.pose = {e.pose.x_m, e.pose.y_m, e.pose.theta_rad};
  rec.features = capture.features;
  rec.capture.lighting = capture.lighting;
  rec.capture.mean_intensity = capture.mean_intensity;
  std::vector<storage::EdgeRecord> edges;
  if (e.node != sm::kNoNode) {
    storage::EdgeRecord er;
    er.from_node = e.node;
    er.to_node = storage::kNewNodeId;
    edges.push_back(er);
  }
  // Nearby nodes this view also sees, and nodes the drive from the previous node passed through
  // (see StoreNodeOptions). A failed look-up only loses links, never the node: the previous
  // node's edge keeps the graph connected.
  if (options.link_radius_m > 0 || options.pass_radius_m > 0) {
    auto nodes = store.ListNodes();
    if (nodes.ok()) {
      const storage::NodeSummary* prev = nullptr;
      for (const storage::NodeSummary& ns : *nodes)
        if (ns.id == static_cast<int64_t>(e.node)) prev = &ns;
      auto seen = [&](int64_t id) {
        auto f = store.GetFeatures(id);
        return f.ok() && Observe(capture.features, *f).positive >= options.link_min_matches;
      };
      for (const storage::NodeSummary& ns : *nodes) {
        if (prev != nullptr && ns.id == prev->id) continue;
        const double near = std::hypot(ns.pose.x_m - e.pose.x_m, ns.pose.y_m - e.pose.y_m);
        // A nearby node must be seen; one the drive from the previous node went through needs
        // no view: the leg from it to the new node is as drivable as the one driven.
        const bool link = near <= options.link_radius_m
                              ? seen(ns.id)
                              : prev != nullptr && PassedThrough(prev->pose, e, ns.pose, options);
        if (!link) continue;
        storage::EdgeRecord er;
        er.from_node = ns.id;
        er.to_node = storage::kNewNodeId;
        edges.push_back(er);
      }
    }
  }
  auto id = store.AddNode(rec, edges);
  if (!id.ok()) return id.status();
  return static_cast<uint32_t>(*id);
}

sm::Command NodeStoredCommand(uint32_t request_id, const Result<uint32_t>& stored) {
  sm::Command reply;
  reply.kind = sm::CommandKind::kNodeStored;
  reply.request_id = request_id;
  if (stored.ok()) {
    reply.node = *stored;
    reply.ok = true;
  } else {
    reply.error = stored.status().code();
  }
  return reply;
}

ScoredNode ScoreNode(storage::MapStore& store, uint32_t id, const Observation& o) {
  ScoredNode s;
  s.score = ScoreWaypoint(o.bearings);
  s.write = store.UpdateNodeScore(
      id, s.score.entropy, std::vector<float>(s.score.histogram.begin(), s.score.histogram.end()));
  return s;
}

Result<LoadedGraph> LoadGraph(storage::MapStore& store) {
  LoadedGraph g;
  auto list = store.ListNodes();
  if (!list.ok()) return list.status();
  for (const storage::NodeSummary& ns : *list) {
    LoadedNode n;
    n.id = static_cast<uint32_t>(ns.id);
    n.name = ns.name;
    n.map_pose = {ns.pose.x_m, ns.pose.y_m, ns.pose.theta_rad};
    n.score = ns.score;
    auto r = store.GetNodeWithoutPanorama(ns.id);
    if (!r.ok()) return r.status();
    double matches = 0;
    for (float c : r->histogram) matches += static_cast<double>(c);
    n.score_matches = static_cast<int32_t>(std::lround(matches));
    n.features = std::move(r->features);
    g.nodes.push_back(std::move(n));
  }
  auto edges = store.ListEdges();
  if (!edges.ok()) return edges.status();
  for (const storage::EdgeRecord& e : *edges)
    g.edges.push_back({static_cast<uint32_t>(e.from_node), static_cast<uint32_t>(e.to_node)});
  return g;
}

std::vector<NodeView> ViewsOf(const std::vector<LoadedNode>& nodes) {
  std::vector<NodeView> v;
  v.reserve(nodes.size());
  for (const LoadedNode& n : nodes) v.push_back({n.id, n.map_pose, &n.features});
  return v;
}

}  // namespace omninav::services
