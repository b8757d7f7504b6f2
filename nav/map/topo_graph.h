// TopoGraph: the topological map in memory — places (nodes) at pose estimates and directed edges
// carrying the odometry between them — and Dijkstra shortest paths over it.
//
// Planning runs on a compact snapshot (CSR: one offsets array, one array of targets, costs and
// blocked flags per edge) rebuilt lazily after a structural change (node/edge added or removed);
// blocking or re-costing an edge patches the snapshot in place. The search is a binary heap with
// lazy deletion (the key stored in the entry) and a per-node generation stamp, so a query touches
// only the nodes it settles (no O(N) reset) and stops when the goal is settled. By default the
// search is goal-directed (see PlanOptions) with a potential that provably keeps it exact. A
// blocked edge is simply not relaxed: Dijkstra routes around it or reports that the goal is
// unreachable.
//
// Ids are the storage ids (int64, never reused). The graph does not persist anything; TopoMap
// (topo_map.h) writes through to the SQLite store first and then updates this graph.
//
// Thread-safety: not thread-safe. One owner (the daemon's planner/storage side); ShortestPath
// mutates search buffers and is therefore non-const.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "drivers/base/status.h"

namespace omninav::map {

using NodeId = int64_t;

struct Pose2d {
  double x_m = 0, y_m = 0, theta_rad = 0;
};

struct GraphNode {
  NodeId id = 0;
  std::string name;
  Pose2d pose;
  double score = 0;
};

struct GraphEdge {
  NodeId from = 0, to = 0;
  double dx_m = 0, dy_m = 0, dtheta_rad = 0;  // odometry from `from` to `to`, in `from`'s frame
  double cost = 0;                            // >= 0
  bool blocked = false;
};

struct Path {
  std::vector<NodeId> nodes;     // from ... to (a single node when from == to)
  std::vector<GraphEdge> edges;  // nodes.size() - 1 edges, in driving order
  double cost = 0;
  size_t settled = 0;  // nodes the search settled (for benchmarks and logs)
};

struct PlanOptions {
  // Goal-directed search (A*) with the potential k * straight-line distance to the goal, where
  // k = min over all edges of cost / distance between their end poses. That potential is
  // consistent, so the path is exactly Dijkstra's; it only settles fewer nodes. false: plain
  // Dijkstra (the benchmark reports both).
  bool goal_directed = true;
};

class TopoGraph {
 public:
  Status AddNode(const GraphNode& node);
  // Removes the node and every edge touching it.
  Status RemoveNode(NodeId id);
  Status RenameNode(NodeId id, const std::string& name);
  Status SetNodePose(NodeId id, const Pose2d& pose);
  Status AddEdge(const GraphEdge& edge);
  Status RemoveEdge(NodeId from, NodeId to);
  Status SetEdgeBlocked(NodeId from, NodeId to, bool blocked);
  Status SetEdgeCost(NodeId from, NodeId to, double cost);

  bool HasNode(NodeId id) const { return index_.count(id) > 0; }
  const GraphNode* FindNode(NodeId id) const;
  const GraphEdge* FindEdge(NodeId from, NodeId to) const;
  const std::vector<GraphNode>& nodes() const { return nodes_; }
  const std::vector<GraphEdge>& edges() const { return edges_; }
  // Outgoing / incoming edges of a node (copies; for tools and reports, not the hot path).
  std::vector<GraphEdge> EdgesFrom(NodeId id) const;
  std::vector<GraphEdge> EdgesTo(NodeId id) const;

  // Cheapest path over unblocked edges. ENOENT for an unknown node, EHOSTUNREACH when blocked or
  // missing edges leave no path (the message says how many blocked edges the search met).
  Result<Path> ShortestPath(NodeId from, NodeId to, const PlanOptions& options = {});
  // The scale k of the goal-directed potential (0: none possible, plain Dijkstra).
  double potential_scale() {
    if (!csr_valid_) BuildCsr();
    return potential_scale_;
  }

  // Builds a graph straight from arrays (benchmarks, imports): nodes must have distinct ids and
  // edges must reference them; checked.
  static Result<TopoGraph> FromParts(std::vector<GraphNode> nodes, std::vector<GraphEdge> edges);

 private:
  void Invalidate() { csr_valid_ = false; }
  void BuildCsr();
  std::optional<size_t> EdgeIndex(NodeId from, NodeId to) const;

  std::vector<GraphNode> nodes_;
  std::unordered_map<NodeId, uint32_t> index_;  // id -> position in nodes_
  std::vector<GraphEdge> edges_;

  // CSR snapshot for planning (positions, not ids).
  bool csr_valid_ = false;
  std::vector<uint32_t> offsets_;    // nodes_.size() + 1
  std::vector<uint32_t> targets_;    // per CSR slot
  std::vector<float> costs_;         // per CSR slot
  std::vector<uint8_t> blocked_;     // per CSR slot
  std::vector<uint32_t> slot_edge_;  // CSR slot -> index in edges_
  std::vector<uint32_t> edge_slot_;  // index in edges_ -> CSR slot

  std::vector<uint32_t> slot_from_;  // CSR slot -> source position
  std::vector<float> px_, py_;       // node poses by position (for the potential)
  double potential_scale_ = 0;
  void UpdatePotentialScale();

  // Search buffers, reused between queries.
  struct SearchNode {
    float dist = 0;
    uint32_t stamp = 0;  // == generation: reached; == generation + 1: settled
  };
  struct HeapEntry {
    float key;
    uint32_t node;
  };
  uint32_t generation_ = 0;
  std::vector<SearchNode> search_;
  std::vector<uint32_t> prev_slot_;
  std::vector<HeapEntry> heap_;
};

}  // namespace omninav::map
