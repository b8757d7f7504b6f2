#include "daemon/services/route_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace omninav::services {

sm::Route PlanRoute(uint32_t request_id, uint32_t from, uint32_t to,
                    std::span<const NodeView> nodes, std::span<const EdgeView> edges) {
  sm::Route r;
  r.request_id = request_id;
  const size_t n = nodes.size();
  auto index = [&](uint32_t id) -> int {
    for (size_t i = 0; i < n; ++i)
      if (nodes[i].id == id) return static_cast<int>(i);
    return -1;
  };
  const int s = index(from), g = index(to);
  if (s < 0 || g < 0) return r;
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<int> prev(n, -1);
  std::vector<bool> done(n, false);
  dist[static_cast<size_t>(s)] = 0;
  for (size_t it = 0; it < n; ++it) {
    int u = -1;
    for (size_t i = 0; i < n; ++i)
      if (!done[i] && (u < 0 || dist[i] < dist[static_cast<size_t>(u)])) u = static_cast<int>(i);
    if (u < 0 || !std::isfinite(dist[static_cast<size_t>(u)])) break;
    done[static_cast<size_t>(u)] = true;
    for (const auto& [a, b] : edges) {
      const int ia = index(a), ib = index(b);
      int v = -1;
      if (ia == u) v = ib;
      if (ib == u) v = ia;
      if (v < 0) continue;
      const auto& pu = nodes[static_cast<size_t>(u)].map_pose;
      const auto& pv = nodes[static_cast<size_t>(v)].map_pose;
      const double d = dist[static_cast<size_t>(u)] + std::hypot(pu.x_m - pv.x_m, pu.y_m - pv.y_m);
      if (d < dist[static_cast<size_t>(v)]) {
        dist[static_cast<size_t>(v)] = d;
        prev[static_cast<size_t>(v)] = u;
      }
    }
  }
  if (!std::isfinite(dist[static_cast<size_t>(g)])) return r;
  std::vector<int> path;
  for (int v = g; v >= 0; v = prev[static_cast<size_t>(v)]) path.push_back(v);
  std::reverse(path.begin(), path.end());
  if (path.size() - 1 > static_cast<size_t>(sm::kMaxRouteLegs)) return r;
  r.found = true;
  r.start_node = from;
  r.start_pose = nodes[static_cast<size_t>(s)].map_pose;
  r.start_has_heading = false;
  for (size_t k = 1; k < path.size(); ++k) {
    sm::RouteLeg& leg = r.legs[r.num_legs++];
    const NodeView& tn = nodes[static_cast<size_t>(path[k])];
    leg.to_node = tn.id;
    leg.target = tn.map_pose;
    leg.has_target_heading = (k + 1 == path.size());
  }
  return r;
}

sm::Route PlanRouteFromPose(uint32_t request_id, const sm::Pose2& from_pose, uint32_t to,
                            std::span<const NodeView> nodes, std::span<const EdgeView> edges) {
  // Nearest first; a node the goal cannot be reached from (a part of the graph taught apart) is
  // skipped for the next nearest.
  std::vector<std::pair<double, const NodeView*>> by_distance;
  for (const NodeView& n : nodes)
    by_distance.emplace_back(
        std::hypot(n.map_pose.x_m - from_pose.x_m, n.map_pose.y_m - from_pose.y_m), &n);
  std::stable_sort(by_distance.begin(), by_distance.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  sm::Route r;
  r.request_id = request_id;
  const NodeView* pick = nullptr;
  for (const auto& [d, n] : by_distance) {
    r = PlanRoute(request_id, n->id, to, nodes, edges);
    if (r.found) {
      pick = n;
      break;
    }
  }
  if (pick == nullptr) {
    r = sm::Route{};
    r.request_id = request_id;
    return r;
  }
  if (r.num_legs + 1 > sm::kMaxRouteLegs) {
    r = sm::Route{};
    r.request_id = request_id;
    return r;
  }
  for (int k = r.num_legs; k > 0; --k)
    r.legs[static_cast<size_t>(k)] = r.legs[static_cast<size_t>(k - 1)];
  ++r.num_legs;
  sm::RouteLeg& first = r.legs[0];
  first = sm::RouteLeg{};
  first.to_node = pick->id;
  first.target = pick->map_pose;
  first.has_target_heading = r.num_legs == 1;  // the chosen node is the goal
  return r;
}

sm::Route AnswerPlanRequest(const sm::Effect& e, std::span<const NodeView> nodes,
                            std::span<const EdgeView> edges) {
  if (e.node == sm::kNoNode)
    return PlanRouteFromPose(e.request_id, e.pose, e.other_node, nodes, edges);
  return PlanRoute(e.request_id, e.node, e.other_node, nodes, edges);
}

}  // namespace omninav::services
