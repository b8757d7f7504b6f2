// TopoGraph: the topological map in memory — places (nodes) at pose estimates and directed edges
// carrying the odometry between them — and Dijkstra shortest paths over it.
//
// Planning runs on a compact snapshot (CSR: one offsets array and one 8-byte arc {target, cost}
// per edge, a blocked edge carrying cost +inf) rebuilt lazily after a structural change (node/edge
// added or removed); blocking or re-costing an edge patches the snapshot in place. The search uses
// a radix heap (radix_heap.h: monotone keys, lazy deletion) and a per-node generation stamp, so a
// query touches only the nodes it settles (no O(N) reset), allocates nothing once its buffers
// have grown, and stops when the goal is settled. Dense positions (uint32, the CSR's own index)
// are a different type from the storage ids (NodeId, int64) and never leave this class. By default
// the search is goal-directed (see PlanOptions) with a potential that provably keeps it exact. A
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
#include "nav/map/radix_heap.h"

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

// Landmarks for the goal-directed search (ALT: A*, landmarks, triangle inequality): the exact
// distances from and to a few landmark nodes give, for any v and goal t, the lower bound
// max_L max(d(v,L) - d(t,L), d(L,t) - d(L,v)) <= d(v,t). Unlike the straight line it knows about
// walls and corridors, so it settles a small fraction of the nodes the straight line does.
inline constexpr size_t kPlanLandmarks = 8;

struct PlanOptions {
  // Goal-directed search (A*) with the potential k * straight-line distance to the goal, where
  // k = min over all edges of cost / distance between their end poses. That potential is
  // consistent, so the path is exactly Dijkstra's; it only settles fewer nodes. false: plain
  // Dijkstra (the benchmark reports both).
  bool goal_directed = true;
  // Also use the landmark bound (max with the straight-line one). The landmark distances are
  // computed once per snapshot (2 x kPlanLandmarks full searches, ignoring blocked flags so that
  // blocking or unblocking keeps them valid lower bounds; lowering an edge cost recomputes them).
  bool landmarks = true;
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
  struct Arc {
    uint32_t target;  // dense position
    float cost;       // +inf while the edge is blocked
  };
  std::vector<uint32_t> offsets_;    // nodes_.size() + 1
  std::vector<Arc> arcs_;            // per CSR slot
  std::vector<uint32_t> slot_edge_;  // CSR slot -> index in edges_
  std::vector<uint32_t> edge_slot_;  // index in edges_ -> CSR slot

  std::vector<uint32_t> slot_from_;  // CSR slot -> source position
  std::vector<float> px_, py_;       // node poses by position (for the potential)
  double potential_scale_ = 0;
  void UpdatePotentialScale();
  void BuildLandmarks();
  // Distances from `src` to every position over all edges (blocked or not) at their cost,
  // forward (reverse = false) or against the edge direction.
  void FullSearch(uint32_t src, bool reverse, std::vector<float>& dist);
  bool landmarks_valid_ = false;
  std::vector<uint32_t> rev_offsets_;  // reverse CSR (landmark building only)
  std::vector<Arc> rev_arcs_;
  std::vector<float> real_cost_;      // per forward slot, ignoring blocked
  std::vector<float> landmark_dist_;  // per position: kPlanLandmarks x {d(L, v), d(v, L)}

  // Search buffers, reused between queries.
  struct SearchNode {
    float dist = 0;
    uint32_t stamp = 0;  // == generation: reached; == generation + 1: settled
  };
  uint32_t generation_ = 0;
  std::vector<SearchNode> search_;
  std::vector<uint32_t> prev_slot_;
  RadixHeap heap_;
};

}  // namespace omninav::map
