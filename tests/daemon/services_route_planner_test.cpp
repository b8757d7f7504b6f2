#include "daemon/services/route_planner.h"

#include <gtest/gtest.h>

#include <vector>

#include "nav/vision/feature_set.h"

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

FeatureSet WithFeatures(size_t n) {
  FeatureSet f;
  f.features.resize(n);
  return f;
}

// A lost robot near bare node 2 (a bedroom: node 3, well seen, lies 1.6 m away beyond a wall)
// is sent to node 2 first and from there along the edges, through the door node 5, not in a
// straight line to node 3; bare or not, the nearest node is where the graph is entered.
TEST(ServicesRoutePlanner, FromAPoseEntersTheGraphAtTheNearestNode) {
  const FeatureSet rich = WithFeatures(600), bare = WithFeatures(100);
  const std::vector<NodeView> nodes = {{1, {0, 0, 0}, &rich},
                                       {2, {2, 0, 0}, &bare},
                                       {3, {2, 2, 0}, &rich},
                                       {4, {4, 2, 0.5}, &rich},
                                       {5, {3.5, 0.5, 0}, &rich}};
  const std::vector<EdgeView> edges = {{1, 2}, {2, 5}, {5, 3}, {3, 4}};
  sm::Effect e;
  e.kind = sm::EffectKind::kPlanRoute;
  e.request_id = 7;
  e.node = sm::kNoNode;
  e.other_node = 4;
  e.pose = {2.2, 0.4, 0};  // 0.45 m from node 2, 1.6 m from node 3
  const sm::Route r = AnswerPlanRequest(e, nodes, edges);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.request_id, 7u);
  EXPECT_EQ(r.start_node, 2u);
  ASSERT_EQ(r.num_legs, 4);
  EXPECT_EQ(r.legs[0].to_node, 2u);  // driven to on odometry, homed at (or passed)
  EXPECT_DOUBLE_EQ(r.legs[0].target.x_m, 2.0);
  EXPECT_FALSE(r.legs[0].has_target_heading);
  EXPECT_EQ(r.legs[1].to_node, 5u);
  EXPECT_EQ(r.legs[2].to_node, 3u);
  EXPECT_EQ(r.legs[3].to_node, 4u);
  EXPECT_TRUE(r.legs[3].has_target_heading);

  // The nearest node is the goal: one leg, with the goal's heading.
  e.other_node = 2;
  const sm::Route to_it = AnswerPlanRequest(e, nodes, edges);
  ASSERT_TRUE(to_it.found);
  ASSERT_EQ(to_it.num_legs, 1);
  EXPECT_EQ(to_it.legs[0].to_node, 2u);
  EXPECT_TRUE(to_it.legs[0].has_target_heading);

  // Views without features (planning only) plan the same; a node effect plans as PlanRoute
  // does; no nodes, no route.
  const std::vector<NodeView> plain = {{1, {0, 0, 0}}, {2, {2, 0, 0}}, {3, {2, 2, 0}}};
  const std::vector<EdgeView> line = {{1, 2}, {2, 3}};
  e.other_node = 1;
  const sm::Route near = AnswerPlanRequest(e, plain, line);
  ASSERT_TRUE(near.found);
  EXPECT_EQ(near.legs[0].to_node, 2u);
  EXPECT_EQ(near.legs[1].to_node, 1u);
  e.node = 3;
  EXPECT_EQ(AnswerPlanRequest(e, plain, line).start_node, 3u);
  e.node = sm::kNoNode;
  EXPECT_FALSE(AnswerPlanRequest(e, {}, line).found);
  // The nearest node is not connected to the goal: the nearest one that is.
  const std::vector<EdgeView> cut = {{1, 2}, {3, 4}};
  e.other_node = 4;
  const sm::Route around = AnswerPlanRequest(e, nodes, cut);
  ASSERT_TRUE(around.found);
  EXPECT_EQ(around.start_node, 3u);
  ASSERT_EQ(around.num_legs, 2);
  EXPECT_EQ(around.legs[0].to_node, 3u);
  e.other_node = 42;
  EXPECT_FALSE(AnswerPlanRequest(e, nodes, edges).found);
}

}  // namespace
}  // namespace omninav::services
