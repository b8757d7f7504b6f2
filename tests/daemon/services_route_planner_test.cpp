#include "daemon/services/route_planner.h"

#include <gtest/gtest.h>

#include <vector>

namespace omninav::services {
namespace {

// A square 1-2-3-4 with a long detour 1-5-4: the route takes the shorter side.
TEST(ServicesRoutePlanner, ShortestPathAsLegsWithTheGoalHeadingOnTheLast) {
  const std::vector<NodeView> nodes = {
      {1, {0, 0, 0}}, {2, {1, 0, 0}}, {3, {1, 1, 0}}, {4, {0, 1, 1.57}}, {5, {-3, 0.5, 0}}};
  const std::vector<EdgeView> edges = {{1, 2}, {2, 3}, {3, 4}, {1, 5}, {5, 4}};
  const sm::Route r = PlanRoute(9, 1, 4, nodes, edges);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.request_id, 9u);
  EXPECT_EQ(r.start_node, 1u);
  ASSERT_EQ(r.num_legs, 3);
  EXPECT_EQ(r.legs[0].to_node, 2u);
  EXPECT_EQ(r.legs[1].to_node, 3u);
  EXPECT_EQ(r.legs[2].to_node, 4u);
  EXPECT_FALSE(r.legs[1].has_target_heading);
  EXPECT_TRUE(r.legs[2].has_target_heading);
  EXPECT_DOUBLE_EQ(r.legs[2].target.theta_rad, 1.57);
  // Edges are undirected: back again.
  const sm::Route back = PlanRoute(10, 4, 1, nodes, edges);
  ASSERT_TRUE(back.found);
  EXPECT_EQ(back.num_legs, 3);
}

TEST(ServicesRoutePlanner, UnknownOrUnreachableIsNotFound) {
  const std::vector<NodeView> nodes = {{1, {0, 0, 0}}, {2, {1, 0, 0}}, {3, {5, 5, 0}}};
  const std::vector<EdgeView> edges = {{1, 2}};
  EXPECT_FALSE(PlanRoute(1, 1, 3, nodes, edges).found);
  EXPECT_FALSE(PlanRoute(1, 1, 42, nodes, edges).found);
  const sm::Route self = PlanRoute(1, 2, 2, nodes, edges);
  EXPECT_TRUE(self.found);
  EXPECT_EQ(self.num_legs, 0);
}

}  // namespace
}  // namespace omninav::services
