#include "daemon/services/observation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/daemon/services_fixture.h"

namespace omninav::services {
namespace {

TEST(ServicesObservation, SamePlaceMatchesWellAndHomesTowardTheNode) {
  testing::Views views;
  const FeatureSet node = views.At(3.8, 0.8, 0.0);
  ASSERT_GT(node.size(), 50u);
  const Observation at = Observe(views.At(3.8, 0.8, 0.0), node);
  EXPECT_GT(at.positive, 50);
  EXPECT_GT(at.ratio, 0.3);
  ASSERT_TRUE(at.home.has_value());
  EXPECT_EQ(at.bearings.size(), static_cast<size_t>(at.positive));

  // 0.3 m behind the node (x smaller, robot facing +x): the home vector points forward.
  const Observation behind = Observe(views.At(3.5, 0.8, 0.0), node);
  ASSERT_TRUE(behind.home.has_value());
  EXPECT_LT(behind.positive, at.positive);
  EXPECT_GT(behind.home->vx, 0.0);
  EXPECT_GT(behind.home->norm(), at.home->norm());

  const sm::VisualInput v = ToVisualInput(behind, 7, Timestamp{std::chrono::seconds(3)});
  EXPECT_TRUE(v.valid);
  EXPECT_EQ(v.node, 7u);
  EXPECT_EQ(v.positive_matches, behind.positive);
  EXPECT_TRUE(v.rotation_valid);
  EXPECT_FLOAT_EQ(v.homing_error, static_cast<float>(behind.home->norm()));
}

TEST(ServicesObservation, EmptySetsGiveNoMatchAndHoldHoming) {
  const Observation o = Observe(FeatureSet{}, FeatureSet{});
  EXPECT_EQ(o.positive, 0);
  EXPECT_FALSE(o.home.has_value());
  const sm::VisualInput v = ToVisualInput(o, 3, Timestamp{});
  EXPECT_TRUE(v.valid);
  EXPECT_EQ(v.positive_matches, 0);
  EXPECT_FLOAT_EQ(v.homing_error, 1.0f);
  EXPECT_FALSE(v.rotation_valid);
}

}  // namespace
}  // namespace omninav::services
