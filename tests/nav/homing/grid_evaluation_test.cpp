#include "nav/homing/grid_evaluation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "nav/vision/angles.h"

namespace omninav {
namespace {

constexpr int kCols = 10, kRows = 17, kGc = 2, kGr = 3;

HomeField RotatedField(double rotation_rad) {
  HomeField f(kCols, kRows);
  for (int r = 0; r < kRows; ++r)
    for (int c = 0; c < kCols; ++c) {
      const double a = std::atan2(kGr - r, kGc - c) + rotation_rad;
      f.Set(c, r, GridVector{std::cos(a), std::sin(a)});
    }
  return f;
}

TEST(GridEvaluationTest, PerfectFieldHasZeroErrorAndReturnsEverywhere) {
  const FieldStats s = EvaluateField(RotatedField(0.0), kGc, kGr);
  EXPECT_EQ(s.cells, kCols * kRows - 1);
  EXPECT_NEAR(s.aae_rad, 0.0, 1e-12);
  EXPECT_NEAR(s.median_ae_rad, 0.0, 1e-12);
  EXPECT_EQ(s.rr, 1.0);
}

TEST(GridEvaluationTest, ReversedFieldIsPiAndNeverReturns) {
  const FieldStats s = EvaluateField(RotatedField(kPi), kGc, kGr);
  EXPECT_NEAR(s.aae_rad, kPi, 1e-9);
  EXPECT_EQ(s.rr, 0.0);
}

TEST(GridEvaluationTest, ConstantRotationGivesThatAae) {
  const FieldStats s = EvaluateField(RotatedField(RadFromDeg(30)), kGc, kGr);
  EXPECT_NEAR(s.aae_rad, RadFromDeg(30), 1e-9);
  EXPECT_NEAR(s.median_ae_rad, RadFromDeg(30), 1e-9);
  // 15 deg off still walks home: next to the goal, the goal is the neighbour closest to the ray.
  EXPECT_GT(EvaluateField(RotatedField(RadFromDeg(15)), kGc, kGr).rr, 0.95);
  // 80 deg off circles the goal and mostly times out.
  EXPECT_LT(EvaluateField(RotatedField(RadFromDeg(80)), kGc, kGr).rr, 0.2);
}

TEST(GridEvaluationTest, TwoCellsNextToTheGoalPointingAtEachOtherSinkTheReturnRatio) {
  // homing.md: good AAE, bad RR, when two cells beside the goal trap every walk.
  HomeField f = RotatedField(0.0);
  // Cells (3,4) and (4,4): the first points +x at the second, the second -x back.
  f.Set(3, 4, GridVector{1, 0});
  f.Set(4, 4, GridVector{-1, 0});
  const FieldStats s = EvaluateField(f, kGc, kGr);
  EXPECT_LT(s.aae_rad, RadFromDeg(2));
  std::vector<std::pair<int, int>> path;
  EXPECT_FALSE(ReturnWalk(f, 3, 4, kGc, kGr, &path));
  EXPECT_GT(path.size(), 10u);  // bounced until the timeout
  EXPECT_TRUE(ReturnWalk(f, 0, 0, kGc, kGr));
  EXPECT_LT(s.rr, 1.0);
}

TEST(GridEvaluationTest, FailedCellsCountAsPiAndAbsentCellsAreSkipped) {
  HomeField f(3, 3);
  f.Set(0, 0, GridVector{1, 1});             // exact
  f.Set(1, 0, std::nullopt);                 // homing failed
  f.Set(2, 0, GridVector{std::nan(""), 0});  // non-finite is stored as failed
  f.Set(1, 1, GridVector{0, 0});             // the goal
  const FieldStats s = EvaluateField(f, 1, 1);
  EXPECT_EQ(s.cells, 3);
  EXPECT_EQ(s.failed, 2);
  EXPECT_NEAR(s.aae_rad, 2 * kPi / 3, 1e-9);
  EXPECT_NEAR(s.rr, 1.0 / 3, 1e-9);
  EXPECT_TRUE(std::isnan(s.ae_rad[5]));  // (2,1) absent
  EXPECT_EQ(AngularError(GridVector{0, 0}, 0, 0, 1, 1), kPi);
}

TEST(GridEvaluationTest, WalksCoastAcrossAbsentCellsOnTheirLastVector) {
  // A row of cells with a gap (furniture) between the start and the goal.
  HomeField f(6, 1);
  for (int c : {0, 1, 4, 5}) f.Set(c, 0, GridVector{1, 0});
  f.Set(5, 0, GridVector{0, 0});  // goal
  EXPECT_TRUE(ReturnWalk(f, 0, 0, 5, 0));
  // Starting on an absent cell has nothing to coast on.
  EXPECT_FALSE(ReturnWalk(f, 2, 0, 5, 0));
}

}  // namespace
}  // namespace omninav
