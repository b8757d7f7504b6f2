#include "nav/localization/acceptance.h"

#include <gtest/gtest.h>

#include <cmath>

namespace omninav::localization {
namespace {

Candidate C(int64_t node, int positives, int features) {
  Candidate c;
  c.node = node;
  c.positive_matches = positives;
  c.node_features = features;
  c.ratio = features > 0 ? static_cast<double>(positives) / features : 0.0;
  return c;
}

TEST(RatioBound, WilsonIntervalValues) {
  // p = 0.5, n = 100, z = 1: (0.505 -+ sqrt(0.0025 + 0.000025)) / 1.01.
  EXPECT_NEAR(RatioBound(50, 100, 1.0, false), (0.505 - std::sqrt(0.002525)) / 1.01, 1e-12);
  EXPECT_NEAR(RatioBound(50, 100, 1.0, true), (0.505 + std::sqrt(0.002525)) / 1.01, 1e-12);
  // Nothing matched out of n still leaves z^2 / (n + z^2) of room.
  EXPECT_NEAR(RatioBound(0, 99, 1.0, true), 0.01, 1e-12);
  EXPECT_EQ(RatioBound(0, 99, 1.0, false), 0.0);
  EXPECT_NEAR(RatioBound(10, 10, 1.0, true), 1.0, 1e-12);
  EXPECT_EQ(RatioBound(3, 0, 1.0, true), 0.0);           // no features: nothing measured
  EXPECT_DOUBLE_EQ(RatioBound(3, 12, 0.0, true), 0.25);  // z = 0: the point ratio
  // The bounds bracket the ratio and widen with z and with fewer trials.
  for (size_t n : {20u, 60u, 200u})
    for (size_t k = 0; k <= n; k += n / 10) {
      const double p = static_cast<double>(k) / static_cast<double>(n);
      EXPECT_LE(RatioBound(k, n, 1.0, false), p + 1e-12);
      EXPECT_GE(RatioBound(k, n, 1.0, true), p - 1e-12);
      EXPECT_LE(RatioBound(k, n, 2.0, false), RatioBound(k, n, 1.0, false) + 1e-12);
    }
  EXPECT_GT(RatioBound(3, 10, 1.0, true) - RatioBound(3, 10, 1.0, false),
            RatioBound(30, 100, 1.0, true) - RatioBound(30, 100, 1.0, false));
}

TEST(Decide, AClearWinnerIsAccepted) {
  const Acceptance a = Decide({C(1, 100, 200), C(2, 20, 200)}, {});
  EXPECT_TRUE(a.accepted) << a.reason;
  EXPECT_NEAR(a.second_over_best, 0.2, 1e-12);
  EXPECT_GT(a.second_over_best_bound, a.second_over_best);
  EXPECT_LE(a.second_over_best_bound, 0.7);
  EXPECT_EQ(a.reason.rfind("accepted", 0), 0u) << a.reason;
}

TEST(Decide, SmallCountsThatPassOnlyAsPointRatiosAreAmbiguous) {
  // 14 vs 9 positives of 150: 0.64 as point ratios, not distinguishable as counts.
  const Acceptance a = Decide({C(1, 14, 150), C(2, 9, 150)}, {});
  EXPECT_LE(a.second_over_best, 0.7);
  EXPECT_FALSE(a.accepted);
  EXPECT_GT(a.second_over_best_bound, 0.7);
  EXPECT_NE(a.reason.find("ambiguous"), std::string::npos) << a.reason;
  // Half the best's ratio: on 14 against 7 positives still chance, on ten times that a winner.
  EXPECT_FALSE(Decide({C(1, 14, 150), C(2, 7, 150)}, {}).accepted);
  EXPECT_TRUE(Decide({C(1, 140, 1500), C(2, 70, 1500)}, {}).accepted);
  // z = 0 is the old point rule, which accepted it.
  EXPECT_TRUE(Decide({C(1, 14, 150), C(2, 9, 150)}, {.confidence_z = 0}).accepted);
}

TEST(Decide, TiesAndEqualNodesAreAmbiguous) {
  EXPECT_FALSE(Decide({C(1, 40, 100), C(2, 40, 100)}, {}).accepted);
  const Acceptance a = Decide({C(1, 40, 100), C(2, 40, 100)}, {.confidence_z = 0});
  EXPECT_FALSE(a.accepted);
  EXPECT_DOUBLE_EQ(a.second_over_best, 1.0);
}

TEST(Decide, FloorsOnFeaturesAndPositives) {
  // 14 of 20 (r 0.7) against 45 of 150 (0.3): passes on the bounds, but 20 features are too few.
  const std::vector<Candidate> poor = {C(1, 14, 20), C(2, 45, 150)};
  AcceptanceOptions no_floor;
  no_floor.min_node_features = 0;
  EXPECT_TRUE(Decide(poor, no_floor).accepted);
  const Acceptance a = Decide(poor, {});
  EXPECT_FALSE(a.accepted);
  EXPECT_NE(a.reason.find("too few features"), std::string::npos) << a.reason;
  EXPECT_TRUE(Decide({C(1, 14, 30), C(2, 0, 150)}, {}).accepted);  // at the floor: judged
  const Acceptance b = Decide({C(1, 11, 30), C(2, 0, 150)}, {});
  EXPECT_FALSE(b.accepted);
  EXPECT_NE(b.reason.find("too few positive matches"), std::string::npos) << b.reason;
}

TEST(Decide, OneCandidateOrNone) {
  EXPECT_TRUE(Decide({C(1, 30, 100)}, {}).accepted);  // no other node was matched
  const Acceptance none = Decide({}, {});
  EXPECT_FALSE(none.accepted);
  EXPECT_EQ(none.reason, "no candidate node");
  const Acceptance zero = Decide({C(1, 0, 100), C(2, 0, 100)}, {.min_positive_matches = 0});
  EXPECT_FALSE(zero.accepted);  // r_best is 0: nothing to accept
}

}  // namespace
}  // namespace omninav::localization
