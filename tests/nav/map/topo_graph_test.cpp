#include "nav/map/topo_graph.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>

namespace omninav::map {
namespace {

TopoGraph Line(int n) {
  TopoGraph g;
  for (int i = 1; i <= n; ++i) EXPECT_TRUE(g.AddNode({i, "n" + std::to_string(i), {}, 0}).ok());
  for (int i = 1; i < n; ++i) {
    EXPECT_TRUE(g.AddEdge({i, i + 1, 1, 0, 0, 1.0, false}).ok());
    EXPECT_TRUE(g.AddEdge({i + 1, i, -1, 0, 0, 1.0, false}).ok());
  }
  return g;
}

TEST(TopoGraph, PathAlongALine) {
  TopoGraph g = Line(5);
  auto p = g.ShortestPath(1, 5);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_EQ(p->nodes, (std::vector<NodeId>{1, 2, 3, 4, 5}));
  EXPECT_EQ(p->edges.size(), 4u);
  EXPECT_DOUBLE_EQ(p->cost, 4.0);
  auto self = g.ShortestPath(3, 3);
  ASSERT_TRUE(self.ok());
  EXPECT_EQ(self->nodes, std::vector<NodeId>{3});
  EXPECT_EQ(self->cost, 0.0);
}

TEST(TopoGraph, BlockedEdgeIsReroutedOrUnreachable) {
  // Square 1-2-3-4-1 plus a short cut 1-3.
  TopoGraph g;
  for (int i = 1; i <= 4; ++i) ASSERT_TRUE(g.AddNode({i, "", {}, 0}).ok());
  auto both = [&](NodeId a, NodeId b, double c) {
    ASSERT_TRUE(g.AddEdge({a, b, 0, 0, 0, c, false}).ok());
    ASSERT_TRUE(g.AddEdge({b, a, 0, 0, 0, c, false}).ok());
  };
  both(1, 2, 1);
  both(2, 3, 1);
  both(3, 4, 1.5);
  both(4, 1, 1.5);
  both(1, 3, 1.2);
  EXPECT_EQ(g.ShortestPath(1, 3)->nodes, (std::vector<NodeId>{1, 3}));
  ASSERT_TRUE(g.SetEdgeBlocked(1, 3, true).ok());
  EXPECT_EQ(g.ShortestPath(1, 3)->nodes, (std::vector<NodeId>{1, 2, 3}));
  EXPECT_EQ(g.ShortestPath(3, 1)->nodes, (std::vector<NodeId>{3, 1}));  // other direction open
  ASSERT_TRUE(g.SetEdgeBlocked(2, 3, true).ok());
  EXPECT_EQ(g.ShortestPath(1, 3)->nodes, (std::vector<NodeId>{1, 4, 3}));
  EXPECT_DOUBLE_EQ(g.ShortestPath(1, 3)->cost, 3.0);
  ASSERT_TRUE(g.SetEdgeBlocked(4, 3, true).ok());
  auto none = g.ShortestPath(1, 3);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().code(), EHOSTUNREACH);
  EXPECT_NE(none.status().message().find("3 blocked edges met"), std::string::npos)
      << none.status().message();
  ASSERT_TRUE(g.SetEdgeBlocked(1, 3, false).ok());
  EXPECT_EQ(g.ShortestPath(1, 3)->nodes, (std::vector<NodeId>{1, 3}));
  ASSERT_TRUE(g.SetEdgeCost(1, 3, 10).ok());
  EXPECT_EQ(g.ShortestPath(1, 3)->nodes, (std::vector<NodeId>{1, 3}));  // the only open way
}

TEST(TopoGraph, EditsAndErrors) {
  TopoGraph g = Line(4);
  EXPECT_EQ(g.AddNode({2, "", {}, 0}).code(), EEXIST);
  EXPECT_EQ(g.AddEdge({1, 2, 0, 0, 0, 1, false}).code(), EEXIST);
  EXPECT_EQ(g.AddEdge({1, 9, 0, 0, 0, 1, false}).code(), ENOENT);
  EXPECT_EQ(g.AddEdge({1, 1, 0, 0, 0, 1, false}).code(), EINVAL);
  EXPECT_EQ(g.AddEdge({1, 3, 0, 0, 0, -1, false}).code(), EINVAL);
  EXPECT_EQ(g.ShortestPath(1, 42).status().code(), ENOENT);
  ASSERT_TRUE(g.RenameNode(2, "hall").ok());
  EXPECT_EQ(g.FindNode(2)->name, "hall");
  ASSERT_TRUE(g.RemoveNode(3).ok());
  EXPECT_EQ(g.edges().size(), 2u);
  EXPECT_EQ(g.ShortestPath(1, 4).status().code(), EHOSTUNREACH);
  ASSERT_TRUE(g.AddEdge({2, 4, 0, 0, 0, 5, false}).ok());
  EXPECT_EQ(g.ShortestPath(1, 4)->nodes, (std::vector<NodeId>{1, 2, 4}));
  ASSERT_TRUE(g.RemoveEdge(2, 4).ok());
  EXPECT_EQ(g.RemoveEdge(2, 4).code(), ENOENT);
  EXPECT_EQ(g.EdgesFrom(2).size(), 1u);
  EXPECT_EQ(g.EdgesTo(2).size(), 1u);
}

// Against Bellman-Ford on random graphs with random blocked edges.
TEST(TopoGraph, MatchesBellmanFordOnRandomGraphs) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 2 + static_cast<int>(rng() % 60);
    std::vector<GraphNode> nodes;
    for (int i = 0; i < n; ++i) nodes.push_back({100 + i * 3, "", {}, 0});
    std::vector<GraphEdge> edges;
    const int m = static_cast<int>(rng() % static_cast<unsigned>(4 * n));
    std::set<std::pair<int, int>> seen;
    for (int k = 0; k < m; ++k) {
      const int a = static_cast<int>(rng() % static_cast<unsigned>(n));
      const int b = static_cast<int>(rng() % static_cast<unsigned>(n));
      if (a == b || !seen.insert({a, b}).second) continue;
      edges.push_back({nodes[static_cast<size_t>(a)].id, nodes[static_cast<size_t>(b)].id, 0, 0, 0,
                       static_cast<double>(rng() % 100) / 10.0, rng() % 5 == 0});
    }
    auto g = TopoGraph::FromParts(nodes, edges);
    ASSERT_TRUE(g.ok());
    // Odd trials: plan once (landmarks built), then lower costs and unblock edges in place, which
    // must not leave stale landmark bounds behind (they would overestimate and miss the best path).
    if (trial % 2 == 1 && !edges.empty()) {
      (void)g->ShortestPath(nodes[0].id, nodes.back().id);
      for (size_t k = 0; k < edges.size(); k += 3) {
        edges[k].cost = edges[k].cost / 4;
        ASSERT_TRUE(g->SetEdgeCost(edges[k].from, edges[k].to, edges[k].cost).ok());
        edges[k].blocked = false;
        ASSERT_TRUE(g->SetEdgeBlocked(edges[k].from, edges[k].to, false).ok());
      }
    }
    const NodeId src = nodes[0].id;
    std::map<NodeId, double> d;
    for (auto& nd : nodes) d[nd.id] = std::numeric_limits<double>::infinity();
    d[src] = 0;
    for (int it = 0; it < n; ++it)
      for (auto& e : edges)
        if (!e.blocked && d[e.from] + e.cost < d[e.to]) d[e.to] = d[e.from] + e.cost;
    for (auto& nd : nodes) {
      auto p = g->ShortestPath(src, nd.id);
      if (std::isinf(d[nd.id])) {
        EXPECT_EQ(p.status().code(), EHOSTUNREACH);
        continue;
      }
      ASSERT_TRUE(p.ok());
      EXPECT_NEAR(p->cost, d[nd.id], 1e-4);
      auto plain = g->ShortestPath(src, nd.id, {.goal_directed = false});
      ASSERT_TRUE(plain.ok());
      EXPECT_NEAR(plain->cost, d[nd.id], 1e-4);
      double sum = 0;
      for (auto& e : p->edges) {
        EXPECT_FALSE(e.blocked);
        sum += e.cost;
      }
      EXPECT_NEAR(sum, p->cost, 1e-4);
      EXPECT_EQ(p->nodes.front(), src);
      EXPECT_EQ(p->nodes.back(), nd.id);
    }
  }
}

TEST(TopoGraph, FromPartsRejectsBadInput) {
  EXPECT_FALSE(TopoGraph::FromParts({{1, "", {}, 0}, {1, "", {}, 0}}, {}).ok());
  EXPECT_FALSE(TopoGraph::FromParts({{1, "", {}, 0}}, {{1, 2, 0, 0, 0, 1, false}}).ok());
}

}  // namespace
}  // namespace omninav::map

namespace omninav::map {
namespace {

// Dijkstra's use: interleaved pushes never below the last pop; pops come out sorted, and a key
// pushed a rounding error below the last pop is clamped up instead of breaking the order.
TEST(RadixHeap, PopsInOrderUnderMonotonePushes) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> step(0.0f, 3.0f);
  RadixHeap heap;
  for (int round = 0; round < 3; ++round) {
    heap.Clear();
    float last = 0;
    std::multiset<float> mirror;
    heap.Push(0.0f, 0);
    mirror.insert(0.0f);
    float prev_pop = -1;
    for (int i = 0; i < 5000; ++i) {
      if (!heap.empty() && (rng() % 3 == 0 || mirror.size() > 200)) {
        float key = 0;
        heap.Pop(&key);
        EXPECT_GE(key, prev_pop);
        EXPECT_EQ(key, *mirror.begin());
        mirror.erase(mirror.begin());
        prev_pop = last = key;
      } else {
        const float k = last + step(rng);
        heap.Push(k, static_cast<uint32_t>(i));
        mirror.insert(k);
      }
    }
    while (!heap.empty()) {
      float key = 0;
      heap.Pop(&key);
      EXPECT_EQ(key, *mirror.begin());
      mirror.erase(mirror.begin());
    }
  }
  heap.Clear();
  heap.Push(5.0f, 1);
  float key = 0;
  EXPECT_EQ(heap.Pop(&key), 1u);
  heap.Push(4.9999995f, 2);  // below the last pop: clamped
  EXPECT_EQ(heap.Pop(&key), 2u);
  EXPECT_EQ(key, 5.0f);
}

}  // namespace
}  // namespace omninav::map
