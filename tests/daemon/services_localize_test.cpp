#include "daemon/services/localize.h"

#include <gtest/gtest.h>

#include <vector>

#include "tests/daemon/services_fixture.h"

namespace omninav::services {
namespace {

TEST(ServicesLocalize, PicksTheNodeThePanoramaWasTakenAt) {
  testing::Views views;
  const FeatureSet a = views.At(1.0, 1.0, 0.0), b = views.At(4.2, 2.0, 1.5),
                   c = views.At(8.0, 1.0, 3.0);
  const std::vector<NodeView> nodes = {
      {11, {1.0, 1.0, 0.0}, &a}, {12, {4.2, 2.0, 1.5}, &b}, {13, {8.0, 1.0, 3.0}, &c}};
  const sm::LocalizationInput li = LocalizeView(5, views.At(4.25, 2.0, 0.5), nodes);
  EXPECT_EQ(li.request_id, 5u);
  ASSERT_TRUE(li.accepted) << "ratio " << li.ratio;
  EXPECT_EQ(li.node, 12u);
  EXPECT_DOUBLE_EQ(li.node_pose.x_m, 4.2);
  EXPECT_LE(li.ratio, 0.7f);
  ASSERT_GE(li.num_candidates, 1);
  EXPECT_EQ(li.candidates[0], 12u);
  // Heading 0.5 rad, node stored at 1.5 rad: current minus stored is about -1 rad.
  EXPECT_TRUE(li.rotation_valid);
  EXPECT_NEAR(li.rotation_rad, -1.0, 0.15);
}

TEST(ServicesLocalize, NoNodesOrTwinsAreNotAccepted) {
  testing::Views views;
  const FeatureSet cur = views.At(4.2, 2.0, 0.0);
  const sm::LocalizationInput none = LocalizeView(1, cur, {});
  EXPECT_FALSE(none.accepted);
  EXPECT_EQ(none.node, sm::kNoNode);
  // Two nodes with the same view: ambiguous (ratio 1), both listed.
  const std::vector<NodeView> twins = {{1, {0, 0, 0}, &cur}, {2, {3, 0, 0}, &cur}};
  const sm::LocalizationInput amb = LocalizeView(2, cur, twins);
  EXPECT_FALSE(amb.accepted);
  EXPECT_NEAR(amb.ratio, 1.0f, 1e-6);
  EXPECT_EQ(amb.num_candidates, 2);
  EXPECT_FALSE(amb.best_two_adjacent);  // no edges given, stored 3 m apart
}

TEST(ServicesLocalize, TellsWhetherAmbiguousTwinsAreNeighbours) {
  testing::Views views;
  const FeatureSet cur = views.At(4.2, 2.0, 0.0);
  const FeatureSet far = views.At(1.0, 1.0, 0.0);
  const std::vector<NodeView> twins = {
      {1, {0, 0, 0}, &cur}, {2, {2, 0, 0}, &cur}, {3, {1, 1, 0}, &far}};
  const std::vector<EdgeView> joined = {{3, 1}, {2, 1}};  // either direction counts
  const std::vector<EdgeView> apart = {{1, 3}, {3, 2}};   // both neighbours of 3, not each other
  EXPECT_TRUE(LocalizeView(1, cur, twins, joined).best_two_adjacent);
  EXPECT_FALSE(LocalizeView(2, cur, twins, apart).best_two_adjacent);
  // Not joined, but stored 0.33 m apart (a place the route passed twice): one neighbourhood.
  const std::vector<NodeView> close = {
      {1, {0, 0, 0}, &cur}, {2, {0.3, 0.14, 0}, &cur}, {3, {1, 1, 0}, &far}};
  EXPECT_TRUE(LocalizeView(4, cur, close, apart).best_two_adjacent);
  // An accepted answer is not ambiguous, whatever the edges.
  const std::vector<NodeView> distinct = {{1, {0, 0, 0}, &cur}, {3, {1, 1, 0}, &far}};
  const sm::LocalizationInput ok = LocalizeView(3, cur, distinct, std::vector<EdgeView>{{1, 3}});
  ASSERT_TRUE(ok.accepted) << ok.ratio;
  EXPECT_FALSE(ok.best_two_adjacent);
}

// A node too poor to be judged: 25 of the current view's own features, all re-found (r = 1,
// 25 positives >= 20). The point rule accepted it over the node the view was taken at; a ratio of
// 25 tiny numbers must not be accepted.
TEST(ServicesLocalize, ANodeWithTooFewFeaturesIsNotAccepted) {
  testing::Views views;
  const FeatureSet cur = views.At(4.2, 2.0, 0.0);
  ASSERT_GT(cur.size(), 100u);
  FeatureSet poor;
  poor.panorama_width_px = cur.panorama_width_px;
  poor.panorama_height_px = cur.panorama_height_px;
  poor.features.assign(cur.features.begin(), cur.features.begin() + 25);
  poor.descriptors = cur.descriptors.rowRange(0, 25).clone();
  const FeatureSet here = views.At(4.2, 2.0, 1.0);
  const std::vector<NodeView> nodes = {{1, {4.2, 2.0, 0}, &poor}, {2, {4.2, 2.0, 1.0}, &here}};
  const sm::LocalizationInput li = LocalizeView(1, cur, nodes);
  ASSERT_GE(li.num_candidates, 2);
  EXPECT_EQ(li.candidates[0], 1u);
  EXPECT_FALSE(li.accepted) << "ratio " << li.ratio;
  // Without it the node the view was taken at is accepted.
  const sm::LocalizationInput ok = LocalizeView(2, cur, std::span(nodes).subspan(1));
  EXPECT_TRUE(ok.accepted);
  EXPECT_EQ(ok.node, 2u);
}

}  // namespace
}  // namespace omninav::services
