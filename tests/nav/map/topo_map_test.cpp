#include "nav/map/topo_map.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/storage/test_util.h"

namespace omninav::map {
namespace {

using storage::testing::MakeNode;
using storage::testing::TempDir;

storage::NodeRecord At(double x, double y, double th, uint32_t seed) {
  storage::NodeRecord n = MakeNode(seed, 20);
  n.pose = {x, y, th};
  return n;
}

TEST(RelativePose, InFromFrame) {
  const Pose2d r = RelativePose({1, 1, M_PI / 2}, {1, 3, M_PI});
  EXPECT_NEAR(r.x_m, 2, 1e-12);
  EXPECT_NEAR(r.y_m, 0, 1e-12);
  EXPECT_NEAR(r.theta_rad, M_PI / 2, 1e-12);
}

TEST(TopoMap, MappingChainBranchAndReopen) {
  TempDir dir;
  const std::string path = dir.file("map.db");
  NodeId a, b, c, d;
  {
    auto m = TopoMap::Open(path, {.create_if_missing = true});
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    ASSERT_TRUE(m->StartMapping(std::nullopt).ok());
    a = *m->AddPlace(At(0, 0, 0, 1));
    b = *m->AddPlace(At(2, 0, 0, 2));
    c = *m->AddPlace(At(2, 2, M_PI / 2, 3));
    EXPECT_EQ(m->current_node(), c);
    EXPECT_EQ(m->graph().edges().size(), 4u);
    const GraphEdge* ab = m->graph().FindEdge(a, b);
    ASSERT_NE(ab, nullptr);
    EXPECT_NEAR(ab->dx_m, 2, 1e-12);
    EXPECT_NEAR(ab->cost, 2, 1e-12);
    // Branch from a: a -> d.
    EXPECT_EQ(m->StartMapping(999).code(), ENOENT);
    ASSERT_TRUE(m->StartMapping(a).ok());
    d = *m->AddPlace(At(0, -3, -M_PI / 2, 4));
    EXPECT_NE(m->graph().FindEdge(a, d), nullptr);
    EXPECT_NE(m->graph().FindEdge(d, a), nullptr);
    EXPECT_EQ(m->ShortestPath(d, c)->nodes, (std::vector<NodeId>{d, a, b, c}));
    ASSERT_TRUE(m->Connect(d, c).ok());  // loop closure
    EXPECT_EQ(m->ShortestPath(d, c)->nodes, (std::vector<NodeId>{d, c}));
    ASSERT_TRUE(m->SetEdgeBlocked(d, c, true).ok());
    ASSERT_TRUE(m->RenameNode(b, "kitchen").ok());
  }
  // Everything came back from the file.
  auto m = TopoMap::Open(path, {});
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->graph().nodes().size(), 4u);
  EXPECT_EQ(m->graph().edges().size(), 8u);
  EXPECT_TRUE(m->graph().FindEdge(d, c)->blocked);
  EXPECT_EQ(m->graph().FindNode(b)->name, "kitchen");
  EXPECT_EQ(m->ShortestPath(d, c)->nodes, (std::vector<NodeId>{d, a, b, c}));
  EXPECT_FALSE(m->current_node().has_value());
  // Removing a node removes its edges in the file too.
  ASSERT_TRUE(m->RemoveNode(b).ok());
  EXPECT_EQ(m->ShortestPath(a, c).status().code(), EHOSTUNREACH);
  EXPECT_EQ(m->store().ListEdges()->size(), m->graph().edges().size());
  ASSERT_TRUE(m->RemoveEdge(a, d).ok());
  EXPECT_EQ(m->store().ListEdges()->size(), m->graph().edges().size());
  EXPECT_EQ(m->RemoveEdge(a, d).code(), ENOENT);
}

TEST(TopoMap, FailedStoreWriteLeavesGraphUnchanged) {
  TempDir dir;
  auto m = TopoMap::Open(dir.file("map.db"), {.create_if_missing = true});
  ASSERT_TRUE(m.ok());
  ASSERT_TRUE(m->StartMapping(std::nullopt).ok());
  const NodeId a = *m->AddPlace(At(0, 0, 0, 1));
  storage::NodeRecord bad = At(1, 0, 0, 2);
  bad.features.descriptors = cv::Mat();  // 20 features, no descriptors
  EXPECT_FALSE(m->AddPlace(bad).ok());
  EXPECT_EQ(m->graph().nodes().size(), 1u);
  EXPECT_EQ(m->graph().edges().size(), 0u);
  EXPECT_EQ(m->current_node(), a);
  EXPECT_EQ(m->RenameNode(77, "x").code(), ENOENT);
}

}  // namespace
}  // namespace omninav::map
