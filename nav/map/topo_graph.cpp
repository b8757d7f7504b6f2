#include "nav/map/topo_graph.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace omninav::map {

namespace {
constexpr uint32_t kNoSlot = 0xffffffffu;

// What the search relaxes: the cost, or +inf for a blocked edge (one compare in the hot loop).
float ArcCost(const GraphEdge& e) {
  return e.blocked ? std::numeric_limits<float>::infinity() : static_cast<float>(e.cost);
}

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
  if (csr_valid_) arcs_[edge_slot_[*i]].cost = ArcCost(edges_[*i]);
  return Status::Ok();
}

Status TopoGraph::SetEdgeCost(NodeId from, NodeId to, double cost) {
  if (!(cost >= 0) || !std::isfinite(cost))
    return Status::Invalid(EdgeName(from, to) + ": cost must be finite and >= 0");
  auto i = EdgeIndex(from, to);
  if (!i) return Status(ENOENT, EdgeName(from, to) + " not found");
  // A lower cost can make the landmark bounds overestimate; a higher one cannot.
  if (cost < edges_[*i].cost) landmarks_valid_ = false;
  edges_[*i].cost = cost;
  if (csr_valid_) {
    arcs_[edge_slot_[*i]].cost = ArcCost(edges_[*i]);
    real_cost_[edge_slot_[*i]] = static_cast<float>(cost);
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
  for (uint32_t s = 0; s < arcs_.size(); ++s) {
    const double dx =
        static_cast<double>(px_[slot_from_[s]]) - static_cast<double>(px_[arcs_[s].target]);
    const double dy =
        static_cast<double>(py_[slot_from_[s]]) - static_cast<double>(py_[arcs_[s].target]);
    const double len = std::sqrt(dx * dx + dy * dy);
    const double cost = static_cast<double>(static_cast<float>(edges_[slot_edge_[s]].cost));
    if (len > 1e-9) k = std::min(k, cost / len);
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
  arcs_.resize(m);
  real_cost_.resize(m);
  slot_edge_.resize(m);
  edge_slot_.resize(m);
  std::vector<uint32_t> fill(offsets_.begin(), offsets_.end() - 1);
  for (size_t i = 0; i < m; ++i) {
    const uint32_t s = fill[from_pos[i]]++;
    arcs_[s] = {index_.at(edges_[i].to), ArcCost(edges_[i])};
    real_cost_[s] = static_cast<float>(edges_[i].cost);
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
  heap_.Clear();
  generation_ = 0;
  csr_valid_ = true;
  landmarks_valid_ = false;
}

void TopoGraph::FullSearch(uint32_t src, bool reverse, std::vector<float>& dist) {
  const std::vector<uint32_t>& off = reverse ? rev_offsets_ : offsets_;
  dist.assign(nodes_.size(), std::numeric_limits<float>::infinity());
  std::vector<uint8_t> done(nodes_.size(), 0);
  RadixHeap& heap = heap_;
  heap.Clear();
  dist[src] = 0;
  heap.Push(0, src);
  while (!heap.empty()) {
    const uint32_t u = heap.Pop();
    if (done[u]) continue;
    done[u] = 1;
    for (uint32_t s = off[u]; s < off[u + 1]; ++s) {
      const uint32_t v = reverse ? rev_arcs_[s].target : arcs_[s].target;
      const float nd = dist[u] + (reverse ? rev_arcs_[s].cost : real_cost_[s]);
      if (nd < dist[v]) {
        dist[v] = nd;
        heap.Push(nd, v);
      }
    }
  }
}

void TopoGraph::BuildLandmarks() {
  const size_t n = nodes_.size(), m = arcs_.size();
  // Reverse CSR with the real (unblocked) costs.
  rev_offsets_.assign(n + 1, 0);
  for (size_t s = 0; s < m; ++s) ++rev_offsets_[arcs_[s].target + 1];
  for (size_t v = 0; v < n; ++v) rev_offsets_[v + 1] += rev_offsets_[v];
  rev_arcs_.resize(m);
  std::vector<uint32_t> fill(rev_offsets_.begin(), rev_offsets_.end() - 1);
  for (uint32_t s = 0; s < m; ++s)
    rev_arcs_[fill[arcs_[s].target]++] = {slot_from_[s], real_cost_[s]};

  // Farthest-point selection: each landmark is the node farthest (forward) from those chosen so
  // far (nodes none of them reaches count as farthest), so the landmarks spread to the map's
  // extremities, where their bounds are tightest.
  constexpr size_t L = kPlanLandmarks;
  landmark_dist_.assign(n * 2 * L, std::numeric_limits<float>::infinity());
  std::vector<float> from, to, nearest(n, std::numeric_limits<float>::infinity());
  FullSearch(0, false, from);
  uint32_t next = 0;
  for (size_t l = 0; l < L && n > 0; ++l) {
    float far = -1;
    const std::vector<float>& score = l == 0 ? from : nearest;
    for (uint32_t v = 0; v < n; ++v)
      if (score[v] > far) far = score[v], next = v;
    FullSearch(next, false, from);
    FullSearch(next, true, to);
    for (uint32_t v = 0; v < n; ++v) {
      landmark_dist_[(v * L + l) * 2] = from[v];
      landmark_dist_[(v * L + l) * 2 + 1] = to[v];
      nearest[v] = std::min(nearest[v], from[v]);
    }
  }
  generation_ = 0;  // FullSearch does not use the stamps, but keep the invariant simple
  std::fill(search_.begin(), search_.end(), SearchNode{});
  landmarks_valid_ = true;
}

Result<Path> TopoGraph::ShortestPath(NodeId from, NodeId to, const PlanOptions& options) {
  auto fi = index_.find(from), ti = index_.find(to);
  if (fi == index_.end()) return Status(ENOENT, "node " + std::to_string(from) + " not found");
  if (ti == index_.end()) return Status(ENOENT, "node " + std::to_string(to) + " not found");
  if (!csr_valid_) BuildCsr();
  const bool use_landmarks = options.goal_directed && options.landmarks && !nodes_.empty();
  if (use_landmarks && !landmarks_valid_) BuildLandmarks();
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
  // Landmark bound: d(v,t) >= d(v,L) - d(t,L) and >= d(L,t) - d(L,v) for every landmark L (an
  // infinite term means t cannot be reached from v at all). Scaled by a hair below 1, which keeps
  // it consistent despite float rounding in the stored distances.
  constexpr size_t L = kPlanLandmarks;
  float goal_from[L], goal_to[L];
  if (use_landmarks) {
    for (size_t l = 0; l < L; ++l) {
      goal_from[l] = landmark_dist_[(dst * L + l) * 2];
      goal_to[l] = landmark_dist_[(dst * L + l) * 2 + 1];
    }
  }
  const float* lm = landmark_dist_.data();
  auto h = [&](uint32_t v) {
    float best = 0;
    if (use_h) {
      const float dx = px_[v] - gx, dy = py_[v] - gy;
      best = k * std::sqrt(dx * dx + dy * dy);
    }
    if (use_landmarks) {
      const float* dv = lm + static_cast<size_t>(v) * L * 2;
      float b = 0;
      for (size_t l = 0; l < L; ++l) {
        const float a1 = dv[2 * l + 1] - goal_to[l];  // d(v,L) - d(t,L)
        const float a2 = goal_from[l] - dv[2 * l];    // d(L,t) - d(L,v)
        b = a1 > b ? a1 : b;  // NaN (inf - inf: both unreachable) compares false: ignored
        b = a2 > b ? a2 : b;
      }
      best = std::max(best, b * (1.0f - 1e-5f));
    }
    return best;
  };

  // Radix heap with lazy deletion: an entry whose node was settled meanwhile is skipped when
  // popped (cheaper than decrease-key bookkeeping; the heap holds a few duplicates at most).
  RadixHeap& heap = heap_;
  heap.Clear();
  sn[src] = {0.0f, gen};
  prev[src] = kNoSlot;
  heap.Push(h(src), src);
  const uint32_t* offsets = offsets_.data();
  const Arc* arcs = arcs_.data();
  size_t settled = 0, blocked_seen = 0;
  bool found = false;
  while (!heap.empty()) {
    const uint32_t u = heap.Pop();
    if (sn[u].stamp == gen + 1) continue;  // stale entry
    sn[u].stamp = gen + 1;
    ++settled;
    if (u == dst) {
      found = true;
      break;
    }
    const float du = sn[u].dist;
    for (uint32_t s = offsets[u], end = offsets[u + 1]; s < end; ++s) {
      const Arc a = arcs[s];
      if (!(a.cost < std::numeric_limits<float>::infinity())) {
        ++blocked_seen;
        continue;
      }
      const float nd = du + a.cost;
      SearchNode& sv = sn[a.target];
      if (sv.stamp == gen + 1) continue;
      if (sv.stamp != gen || nd < sv.dist) {
        const float hv = h(a.target);
        if (!(hv < std::numeric_limits<float>::infinity())) continue;  // cannot reach the goal
        sv = {nd, gen};
        prev[a.target] = s;
        heap.Push(nd + hv, a.target);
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
