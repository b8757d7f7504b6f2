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
