#include "nav/homing/ibvs_homing.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/nav/homing/landmark_world.h"

namespace omninav {
namespace {

using testing::Observe;
using testing::RoomLandmarks;

TEST(IbvsHomingTest, InteractionRowsMatchFiniteDifferences) {
  // Moving by a small (dx, dy) changes ln s and b as L predicts for a landmark at range d.
  const std::vector<testing::Landmark> one = {{2.0, 1.0}};
  const double d = std::hypot(2.0, 1.0), eps = 1e-4;
  auto base = Observe(one, 0, 0, 0, 0, 0)[0];
  auto mx = Observe(one, eps, 0, 0, 0, 0)[0];
  auto my = Observe(one, 0, eps, 0, 0, 0)[0];
  auto rot = Observe(one, 0, 0, eps, 0, 0)[0];
  const double b = base.bearing_rad;
  EXPECT_NEAR((std::log(mx.scale) - std::log(base.scale)) / eps, std::cos(b) / d, 1e-3);
  EXPECT_NEAR((std::log(my.scale) - std::log(base.scale)) / eps, std::sin(b) / d, 1e-3);
  EXPECT_NEAR((mx.bearing_rad - b) / eps, std::sin(b) / d, 1e-3);
  EXPECT_NEAR((my.bearing_rad - b) / eps, -std::cos(b) / d, 1e-3);
  EXPECT_NEAR((rot.bearing_rad - b) / eps, -1.0, 1e-3);
}

TEST(IbvsHomingTest, AtTheGoalTheCommandIsZero) {
  auto h = IbvsHoming(Observe(RoomLandmarks(40), 0.2, 0.1, 0.0, 0.2, 0.1));
  ASSERT_TRUE(h.ok());
  EXPECT_NEAR(h->norm(), 0.0, 1e-9);
  ASSERT_TRUE(h->rotation_rad.has_value());
  EXPECT_NEAR(*h->rotation_rad, 0.0, 1e-9);
}

TEST(IbvsHomingTest, ADisplacementGivesACommandBackTowardTheGoal) {
  const auto lms = RoomLandmarks(80);
  for (double a = -3.0; a < 3.2; a += 0.5) {
    for (double dist : {0.05, 0.3, 1.0}) {
      const double dx = dist * std::cos(a), dy = dist * std::sin(a);
      auto h = IbvsHoming(Observe(lms, dx, dy, 0, 0, 0));
      ASSERT_TRUE(h.ok());
      EXPECT_LT(h->vx * dx + h->vy * dy, 0) << "a=" << a << " d=" << dist;
      EXPECT_LT(std::abs(WrapPi(h->direction_rad() - std::atan2(-dy, -dx))), RadFromDeg(30));
    }
  }
}

TEST(IbvsHomingTest, RecoversTheRotationWithAndWithoutAPrior) {
  const auto lms = RoomLandmarks(80);
  const double heading = 0.25;
  auto h = IbvsHoming(Observe(lms, 0.3, -0.2, heading, 0, 0));
  ASSERT_TRUE(h.ok());
  EXPECT_NEAR(*h->rotation_rad, heading, 0.05);
  // A large turn with the rejection's estimate as prior: still the right rotation and direction.
  const double big = 2.5;
  auto g = IbvsHoming(Observe(lms, 0.3, -0.2, big, 0, 0), {}, big + 0.03);
  ASSERT_TRUE(g.ok());
  EXPECT_NEAR(*g->rotation_rad, big, 0.05);
  const double wx = std::cos(big) * g->vx - std::sin(big) * g->vy;
  const double wy = std::sin(big) * g->vx + std::cos(big) * g->vy;
  EXPECT_LT(wx * 0.3 + wy * -0.2, 0);
}

// Landmarks at heights z around the mirror (0.6 m): their elevations carry the range change.
void AddElevations(std::vector<Correspondence>& pairs, const std::vector<testing::Landmark>& lms,
                   double x, double y, double gx, double gy) {
  for (size_t i = 0; i < pairs.size(); ++i) {
    const double z = (i % 3 == 0 ? 1.6 : i % 3 == 1 ? 1.1 : 0.05) - 0.6;
    pairs[i].elevation_rad = std::atan2(z, std::hypot(lms[i].x - x, lms[i].y - y));
    pairs[i].ref_elevation_rad = std::atan2(z, std::hypot(lms[i].x - gx, lms[i].y - gy));
  }
}

TEST(IbvsHomingTest, ElevationsGiveTheScaleChangeWhenSiftSizesAreNoise) {
  const auto lms = RoomLandmarks(60);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> jitter(-0.5, 0.5);  // ln-size noise far above the signal
  IbvsOptions sizes_only, with_elevation;
  sizes_only.bearing_row_weight = with_elevation.bearing_row_weight = 0.0;  // scale rows alone
  sizes_only.elevation_scale_min_rad = 0.0;
  with_elevation.elevation_scale_min_rad = 0.08;
  double err_sizes = 0, err_elev = 0;
  int n = 0;
  for (double a = -3.0; a < 3.2; a += 0.4, ++n) {
    const double dx = 0.6 * std::cos(a), dy = 0.6 * std::sin(a);
    auto pairs = Observe(lms, dx, dy, 0, 0, 0);
    AddElevations(pairs, lms, dx, dy, 0, 0);
    for (auto& p : pairs) p.scale *= std::exp(jitter(rng));
    auto hs = IbvsHoming(pairs, sizes_only);
    auto he = IbvsHoming(pairs, with_elevation);
    ASSERT_TRUE(hs.ok() && he.ok());
    const double truth = std::atan2(-dy, -dx);
    err_sizes += std::abs(WrapPi(hs->direction_rad() - truth));
    err_elev += std::abs(WrapPi(he->direction_rad() - truth));
    EXPECT_LT(he->vx * dx + he->vy * dy, 0) << a;
  }
  EXPECT_LT(err_elev / n, RadFromDeg(10));
  EXPECT_GT(err_sizes / n, 2 * err_elev / n);
}

TEST(IbvsHomingTest, ReweightingFadesMatchesFarOffTheModel) {
  const auto lms = RoomLandmarks(60);
  const double dx = 0.5, dy = -0.3;
  auto pairs = Observe(lms, dx, dy, 0, 0, 0);
  // A fifth of the matches are wrong by 30-40 deg of bearing (inside the rejection's window).
  for (size_t i = 0; i < pairs.size(); i += 5)
    pairs[i].bearing_rad = WrapPi(pairs[i].bearing_rad + RadFromDeg(30 + 2.0 * (i % 6)));
  IbvsOptions plain, robust;
  plain.robust_iterations = 0;
  robust.robust_iterations = 5;
  auto hp = IbvsHoming(pairs, plain);
  auto hr = IbvsHoming(pairs, robust);
  ASSERT_TRUE(hp.ok() && hr.ok());
  const double truth = std::atan2(-dy, -dx);
  const double ep = std::abs(WrapPi(hp->direction_rad() - truth));
  const double er = std::abs(WrapPi(hr->direction_rad() - truth));
  EXPECT_LT(er, ep);
  EXPECT_LT(er, RadFromDeg(10));
  ASSERT_TRUE(hr->rotation_rad && hp->rotation_rad);
  EXPECT_LT(std::abs(*hr->rotation_rad), std::abs(*hp->rotation_rad));
  EXPECT_TRUE(std::isfinite(hr->confidence));
}

TEST(IbvsHomingTest, BadInputIsADefinedError) {
  std::vector<Correspondence> none;
  EXPECT_EQ(IbvsHoming(none).status().code(), ENODATA);
  IbvsOptions o;
  o.assumed_range_m = 0;
  EXPECT_EQ(IbvsHoming(none, o).status().code(), EINVAL);
  auto pairs = Observe(RoomLandmarks(10), 0.1, 0, 0, 0, 0);
  EXPECT_EQ(IbvsHoming(pairs, {}, std::nan("")).status().code(), EINVAL);
  o = {};
  o.robust_bearing_rad = 0;
  EXPECT_EQ(IbvsHoming(pairs, o).status().code(), EINVAL);
  o = {};
  o.robust_iterations = -1;
  EXPECT_EQ(IbvsHoming(pairs, o).status().code(), EINVAL);
  for (auto& p : pairs) p.scale = 0;
  EXPECT_EQ(IbvsHoming(pairs).status().code(), ENODATA);
}

}  // namespace
}  // namespace omninav
