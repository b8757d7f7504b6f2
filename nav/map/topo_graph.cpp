#include "nav/map/topo_graph.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace omninav::map {

namespace {
constexpr uint32_t kNoSlot = 0xffffffffu;

std::string EdgeName(NodeId from, NodeId to) {
  return "edge " + std::to_string(from) + " -> " + std::to_string(to);
}
}  // namespace

Status TopoGraph::AddNode(const GraphNode& node) {
  if (index_.count(node.id)) return Status(EEXIST, "node " + std::to_string(node.id) + " exists");
  index_[node.id] = static_cast<uint32_t>(nodes_.size());
  nodes_.push_back(node);
  Invalidate();
  return Status::Ok();
}

Status TopoGraph::RemoveNode(NodeId id) {
  auto it = index_.find(id);
  if (it == index_.end()) return Status(ENOENT, "node " + std::to_string(id) + " not found");
  edges_.erase(std::remove_if(edges_.begin(), edges_.end(),
                              [id](const GraphEdge& e) { return e.from == id || e.to == id; }),
               edges_.end());
  const uint32_t pos = it->second;
  index_.erase(it);
  if (pos + 1 != nodes_.size()) {
    nodes_[pos] = std::move(nodes_.back());
    index_[nodes_[pos].id] = pos;
  }
  nodes_.pop_back();
  Invalidate();
  return Status::Ok();
}

const GraphNode* TopoGraph::FindNode(NodeId id) const {
  auto it = index_.find(id);
  return it == index_.end() ? nullptr : &nodes_[it->second];
}

Status TopoGraph::RenameNode(NodeId id, const std::string& name) {
  auto it = index_.find(id);
  if (it == index_.end()) return Status(ENOENT, "node " + std::to_string(id) + " not found");
  nodes_[it->second].name = name;
  return Status::Ok();
}

Status TopoGraph::SetNodePose(NodeId id, const Pose2d& pose) {
  auto it = index_.find(id);
  if (it == index_.end()) return Status(ENOENT, "node " + std::to_string(id) + " not found");
  nodes_[it->second].pose = pose;
  Invalidate();  // the goal-directed potential depends on the poses
  return Status::Ok();
}

std::optional<size_t> TopoGraph::EdgeIndex(NodeId from, NodeId to) const {
  // Edges per node are few; when the snapshot is valid use it, else scan.
  if (csr_valid_) {
    auto it = index_.find(from);
    if (it == index_.end()) return std::nullopt;
    for (uint32_t s = offsets_[it->second]; s < offsets_[it->second + 1]; ++s)
      if (edges_[slot_edge_[s]].to == to) return slot_edge_[s];
    return std::nullopt;
  }
  for (size_t i = 0; i < edges_.size(); ++i)
    if (edges_[i].from == from && edges_[i].to == to) return i;
  return std::nullopt;
}

const GraphEdge* TopoGraph::FindEdge(NodeId from, NodeId to) const {
  auto i = EdgeIndex(from, to);
  return i ? &edges_[*i] : nullptr;
}

Status TopoGraph::AddEdge(const GraphEdge& edge) {
  if (!index_.count(edge.from) || !index_.count(edge.to))
    return Status(ENOENT, EdgeName(edge.from, edge.to) + ": no such node");
  if (edge.from == edge.to) return Status::Invalid("an edge cannot connect a node to itself");
  if (!(edge.cost >= 0) || !std::isfinite(edge.cost))
    return Status::Invalid(EdgeName(edge.from, edge.to) + ": cost must be finite and >= 0");
  if (EdgeIndex(edge.from, edge.to))
    return Status(EEXIST, EdgeName(edge.from, edge.to) + " exists");
  edges_.push_back(edge);
  Invalidate();
  return Status::Ok();
}

Status TopoGraph::RemoveEdge(NodeId from, NodeId to) {
  auto i = EdgeIndex(from, to);
  if (!i) return Status(ENOENT, EdgeName(from, to) + " not found");
  edges_.erase(edges_.begin() + static_cast<std::ptrdiff_t>(*i));
  Invalidate();
  return Status::Ok();
}

Status TopoGraph::SetEdgeBlocked(NodeId from, NodeId to, bool blocked) {
  auto i = EdgeIndex(from, to);
  if (!i) return Status(ENOENT, EdgeName(from, to) + " not found");
  edges_[*i].blocked = blocked;
  if (csr_valid_) blocked_[edge_slot_[*i]] = blocked ? 1 : 0;
  return Status::Ok();
}

Status TopoGraph::SetEdgeCost(NodeId from, NodeId to, double cost) {
  if (!(cost >= 0) || !std::isfinite(cost))
    return Status::Invalid(EdgeName(from, to) + ": cost must be finite and >= 0");
  auto i = EdgeIndex(from, to);
  if (!i) return Status(ENOENT, EdgeName(from, to) + " not found");
  edges_[*i].cost = cost;
  if (csr_valid_) {
    costs_[edge_slot_[*i]] = static_cast<float>(cost);
    UpdatePotentialScale();
  }
  return Status::Ok();
}

std::vector<GraphEdge> TopoGraph::EdgesFrom(NodeId id) const {
  std::vector<GraphEdge> out;
  for (const GraphEdge& e : edges_)
    if (e.from == id) out.push_back(e);
  return out;
}

std::vector<GraphEdge> TopoGraph::EdgesTo(NodeId id) const {
  std::vector<GraphEdge> out;
  for (const GraphEdge& e : edges_)
    if (e.to == id) out.push_back(e);
  return out;
}

void TopoGraph::UpdatePotentialScale() {
  // k = min over unblocked-or-not edges of cost / straight-line length between the stored poses
  // (blocked edges count too: unblocking one must not make the potential inadmissible). The float
  // search rounds, so k is shrunk by a hair to stay on the safe side.
  double k = std::numeric_limits<double>::infinity();
  for (uint32_t s = 0; s < targets_.size(); ++s) {
    const double dx =
        static_cast<double>(px_[slot_from_[s]]) - static_cast<double>(px_[targets_[s]]);
    const double dy =
        static_cast<double>(py_[slot_from_[s]]) - static_cast<double>(py_[targets_[s]]);
    const double len = std::sqrt(dx * dx + dy * dy);
    if (len > 1e-9) k = std::min(k, static_cast<double>(costs_[s]) / len);
  }
  potential_scale_ = std::isfinite(k) ? k * (1.0 - 1e-5) : 0.0;
}

void TopoGraph::BuildCsr() {
  const size_t n = nodes_.size(), m = edges_.size();
  offsets_.assign(n + 1, 0);
  std::vector<uint32_t> from_pos(m);
  for (size_t i = 0; i < m; ++i) {
    from_pos[i] = index_.at(edges_[i].from);
    ++offsets_[from_pos[i] + 1];
  }
  for (size_t v = 0; v < n; ++v) offsets_[v + 1] += offsets_[v];
  targets_.resize(m);
  costs_.resize(m);
  blocked_.resize(m);
  slot_edge_.resize(m);
  edge_slot_.resize(m);
  std::vector<uint32_t> fill(offsets_.begin(), offsets_.end() - 1);
  for (size_t i = 0; i < m; ++i) {
    const uint32_t s = fill[from_pos[i]]++;
    targets_[s] = index_.at(edges_[i].to);
    costs_[s] = static_cast<float>(edges_[i].cost);
    blocked_[s] = edges_[i].blocked ? 1 : 0;
    slot_edge_[s] = static_cast<uint32_t>(i);
    edge_slot_[i] = s;
  }
  slot_from_.resize(m);
  for (uint32_t v = 0; v < n; ++v)
    for (uint32_t s = offsets_[v]; s < offsets_[v + 1]; ++s) slot_from_[s] = v;
  px_.resize(n);
  py_.resize(n);
  for (size_t v = 0; v < n; ++v) {
    px_[v] = static_cast<float>(nodes_[v].pose.x_m);
    py_[v] = static_cast<float>(nodes_[v].pose.y_m);
  }
  UpdatePotentialScale();
  search_.assign(n, SearchNode{});
  prev_slot_.resize(n);
  heap_.clear();
  heap_.reserve(std::min<size_t>(n, 1 << 16));
  generation_ = 0;
  csr_valid_ = true;
}

Result<Path> TopoGraph::ShortestPath(NodeId from, NodeId to, const PlanOptions& options) {
  auto fi = index_.find(from), ti = index_.find(to);
  if (fi == index_.end()) return Status(ENOENT, "node " + std::to_string(from) + " not found");
  if (ti == index_.end()) return Status(ENOENT, "node " + std::to_string(to) + " not found");
  if (!csr_valid_) BuildCsr();
  // Generations step by 2: stamp == gen means "reached", gen + 1 means "settled".
  generation_ += 2;
  if (generation_ < 2) {  // wrapped: clear the stamps once every 2^31 queries
    std::fill(search_.begin(), search_.end(), SearchNode{});
    generation_ = 2;
  }
  const uint32_t gen = generation_;
  const uint32_t src = fi->second, dst = ti->second;
  SearchNode* sn = search_.data();
  uint32_t* prev = prev_slot_.data();

  // Goal-directed potential (A*): h(v) = k * |p_v - p_goal| with k = min over edges of
  // cost / straight-line length (potential_scale_), so h is consistent and the result is exactly
  // the Dijkstra shortest path; it only settles fewer nodes. k = 0 (or disabled) is plain Dijkstra.
  const bool use_h = options.goal_directed && potential_scale_ > 0;
  const float k = static_cast<float>(potential_scale_);
  const float gx = px_[dst], gy = py_[dst];
  auto h = [&](uint32_t v) {
    if (!use_h) return 0.0f;
    const float dx = px_[v] - gx, dy = py_[v] - gy;
    return k * std::sqrt(dx * dx + dy * dy);
  };

  // Binary heap with lazy deletion: the key travels with the entry (no indirection per
  // comparison); an entry whose node was settled meanwhile is skipped when popped.
  std::vector<HeapEntry>& heap = heap_;
  heap.clear();
  auto greater = [](const HeapEntry& a, const HeapEntry& b) { return a.key > b.key; };
  sn[src] = {0.0f, gen};
  prev[src] = kNoSlot;
  heap.push_back({h(src), src});
  size_t settled = 0, blocked_seen = 0;
  bool found = false;
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), greater);
    const uint32_t u = heap.back().node;
    heap.pop_back();
    if (sn[u].stamp == gen + 1) continue;  // stale entry
    sn[u].stamp = gen + 1;
    ++settled;
    if (u == dst) {
      found = true;
      break;
    }
    const float du = sn[u].dist;
    for (uint32_t s = offsets_[u], end = offsets_[u + 1]; s < end; ++s) {
      if (blocked_[s]) {
        ++blocked_seen;
        continue;
      }
      const uint32_t v = targets_[s];
      const float nd = du + costs_[s];
      SearchNode& sv = sn[v];
      if (sv.stamp == gen + 1) continue;
      if (sv.stamp != gen || nd < sv.dist) {
        sv = {nd, gen};
        prev[v] = s;
        heap.push_back({nd + h(v), v});
        std::push_heap(heap.begin(), heap.end(), greater);
      }
    }
  }
  if (!found)
    return Status(EHOSTUNREACH, "no path from node " + std::to_string(from) + " to node " +
                                    std::to_string(to) + " (" + std::to_string(blocked_seen) +
                                    " blocked edges met, " + std::to_string(settled) +
                                    " nodes reachable)");
  Path path;
  path.settled = settled;
  for (uint32_t v = dst; v != src;) {
    const uint32_t s = prev[v];
    path.edges.push_back(edges_[slot_edge_[s]]);
    v = slot_from_[s];
  }
  std::reverse(path.edges.begin(), path.edges.end());
  path.nodes.push_back(from);
  for (const GraphEdge& e : path.edges) {
    path.nodes.push_back(e.to);
    path.cost += e.cost;  // exact, in double (the search itself sums floats)
  }
  return path;
}

Result<TopoGraph> TopoGraph::FromParts(std::vector<GraphNode> nodes, std::vector<GraphEdge> edges) {
  TopoGraph g;
  g.index_.reserve(nodes.size());
  for (uint32_t i = 0; i < nodes.size(); ++i) {
    if (!g.index_.emplace(nodes[i].id, i).second)
      return Status::Invalid("duplicate node id " + std::to_string(nodes[i].id));
  }
  for (const GraphEdge& e : edges) {
    if (!g.index_.count(e.from) || !g.index_.count(e.to))
      return Status(ENOENT, EdgeName(e.from, e.to) + ": no such node");
    if (e.from == e.to || !(e.cost >= 0) || !std::isfinite(e.cost))
      return Status::Invalid(EdgeName(e.from, e.to) + ": self-loop or bad cost");
  }
  g.nodes_ = std::move(nodes);
  g.edges_ = std::move(edges);
  return g;
}

}  // namespace omninav::map
