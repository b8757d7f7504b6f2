// TopoMap: the robot's map as the daemon uses it — the SQLite store (storage/map_store.h) and the
// in-memory TopoGraph kept in step, plus the mapping session (which node the next place connects
// to).
//
// Every change is written to the store first (one transaction, durable on return) and applied to
// the graph only after the commit, so the graph never holds something the file does not.
//
// Mapping: StartMapping() at nothing (a new map or a new disconnected piece) or at any existing
// node; each AddPlace() stores a node at the robot's current place, connected both ways to the
// previous one with the odometry difference, and makes it the current node. Starting again from
// an older node and adding places makes a branch. The caller gives node poses in the map frame
// (when mapping restarts at node X the robot's odometry is re-based on X's stored pose).
//
// Thread-safety: one owner thread (the daemon's storage thread).
#pragma once

#include <optional>
#include <string>

#include "drivers/base/status.h"
#include "nav/map/topo_graph.h"
#include "storage/map_store.h"

namespace omninav::map {

struct TopoMapOptions {
  // Edge cost = driven distance + turn_cost_m_per_rad * |heading change| (turning in place costs
  // time too); 0 = distance only.
  double turn_cost_m_per_rad = 0.1;
  // Floor for an edge's cost so two places recorded at the same spot still cost something.
  double min_edge_cost_m = 0.01;
};

// The odometry from pose `a` to pose `b` expressed in `a`'s frame (what an edge a -> b stores).
Pose2d RelativePose(const Pose2d& a, const Pose2d& b);

class TopoMap {
 public:
  static Result<TopoMap> Open(const std::string& path,
                              const storage::MapStoreOptions& store_options,
                              const TopoMapOptions& options = {});
  // Builds the graph from an already open store.
  static Result<TopoMap> FromStore(storage::MapStore store, const TopoMapOptions& options = {});

  TopoGraph& graph() { return graph_; }
  const TopoGraph& graph() const { return graph_; }
  storage::MapStore& store() { return store_; }

  // --- mapping session ---
  // nullopt: the next place starts a new, unconnected piece. ENOENT for an unknown node.
  Status StartMapping(std::optional<NodeId> at_node);
  std::optional<NodeId> current_node() const { return current_; }
  // Stores the node (pose = where the robot is, map frame) with edges current <-> new, and makes
  // it current. Returns the new id once committed.
  Result<NodeId> AddPlace(const storage::NodeRecord& node);
  // Adds edges a <-> b (or only a -> b) computed from the two stored poses (loop closure).
  Status Connect(NodeId a, NodeId b, bool both_directions = true);

  // --- editing ---
  Status RenameNode(NodeId id, const std::string& name);
  Status RemoveNode(NodeId id);  // and its edges; the session's current node is forgotten if it is
  Status RemoveEdge(NodeId from, NodeId to);
  Status SetEdgeBlocked(NodeId from, NodeId to, bool blocked);

  Result<Path> ShortestPath(NodeId from, NodeId to) { return graph_.ShortestPath(from, to); }

  double EdgeCost(const Pose2d& relative) const;

 private:
  TopoMap(storage::MapStore store, const TopoMapOptions& options)
      : store_(std::move(store)), options_(options) {}
  storage::EdgeRecord MakeEdge(NodeId from, NodeId to, const Pose2d& from_pose,
                               const Pose2d& to_pose) const;

  storage::MapStore store_;
  TopoMapOptions options_;
  TopoGraph graph_;
  std::optional<NodeId> current_;
};

}  // namespace omninav::map
