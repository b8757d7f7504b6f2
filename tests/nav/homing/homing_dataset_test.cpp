// The Vardy-layout database path of `omninav-bench homing --dataset DIR`: DIR/<x>_<y>.pgm, x the
// column, y the row. A rendered grid written in that layout and read back gives the same features
// and the same home-vector field; a hand-made layout is indexed as the names say; bad
// directories and files are errors that name them.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "daemon/bench/homing_grid.h"
#include "drivers/sim/world.h"

namespace omninav::bench {
namespace {

namespace fs = std::filesystem;

std::string SourceDir() {
  const char* s = std::getenv("OMNINAV_SOURCE_DIR");
  return s ? s : ".";
}

// A fresh empty directory under the test's temporary directory.
std::string FreshDir(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / ("omninav_dataset_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

TEST(HomingDatasetTest, ARenderedGridRoundTripsThroughTheVardyLayout) {
  auto world = sim::LoadWorld(SourceDir() + "/etc/worlds/small.json");
  ASSERT_TRUE(world.ok()) << world.status().message();
  GridSpec grid;
  grid.cols = 4;
  grid.rows = 3;
  grid.ref_c = 1;
  grid.ref_r = 1;
  grid = AutoPlaceGrid(*world, grid, 0.25);
  const std::vector<char> present = ReachableCells(*world, grid, 0.25);
  const int n_present = static_cast<int>(std::count(present.begin(), present.end(), 1));
  ASSERT_GE(n_present, 6);

  const VisualHomingOptions options;
  auto rendered = RenderGrid(*world, OmniCalibration{}, grid, present, Condition{}, options, 1,
                             kKeepAllPanoramas);
  ASSERT_TRUE(rendered.ok()) << rendered.status().message();
  const std::string dir = FreshDir("roundtrip");
  ASSERT_TRUE(WriteDataset(dir, *rendered, grid.cols).ok());
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.path().extension() == ".pgm";
  EXPECT_EQ(files, n_present);

  auto vh = VisualHoming::Create(OmniCalibration{}, options);
  ASSERT_TRUE(vh.ok());
  int cols = 0, rows = 0;
  auto read = ReadDataset(dir, vh->geometry(), options.features, cols, rows);
  ASSERT_TRUE(read.ok()) << read.status().message();
  ASSERT_LE(cols, grid.cols);
  ASSERT_LE(rows, grid.rows);
  for (int r = 0; r < grid.rows; ++r) {
    for (int c = 0; c < grid.cols; ++c) {
      const CellView& a = rendered->cells[static_cast<size_t>(r * grid.cols + c)];
      const bool in_read = c < cols && r < rows;
      const CellView* b = in_read ? &read->cells[static_cast<size_t>(r * cols + c)] : nullptr;
      ASSERT_EQ(a.present, b && b->present) << c << "," << r;
      if (!a.present) continue;
      // PGM is lossless: the same panorama gives the same keypoints and descriptors.
      ASSERT_EQ(a.features.size(), b->features.size()) << c << "," << r;
      ASSERT_GT(a.features.size(), 0u);
      EXPECT_EQ(cv::norm(a.features.descriptors, b->features.descriptors, cv::NORM_INF), 0.0);
      for (size_t i = 0; i < a.features.size(); ++i)
        EXPECT_FLOAT_EQ(a.features.features[i].bearing_rad, b->features.features[i].bearing_rad);
    }
  }
  // The same field from both.
  const size_t ref = static_cast<size_t>(grid.ref_r * grid.cols + grid.ref_c);
  const FieldResult fa = EvaluateReference(*vh, *rendered, rendered->cells[ref].features, grid.cols,
                                           grid.rows, grid.ref_c, grid.ref_r);
  const size_t ref_b = static_cast<size_t>(grid.ref_r * cols + grid.ref_c);
  const FieldResult fb = EvaluateReference(*vh, *read, read->cells[ref_b].features, cols, rows,
                                           grid.ref_c, grid.ref_r);
  EXPECT_EQ(fa.stats.cells, fb.stats.cells);
  EXPECT_DOUBLE_EQ(fa.stats.aae_rad, fb.stats.aae_rad);
  EXPECT_DOUBLE_EQ(fa.stats.rr, fb.stats.rr);
  EXPECT_EQ(fa.stats.cells, n_present - 1);
}

cv::Mat Pattern(int seed) {
  cv::Mat img(180, 720, CV_8UC1, cv::Scalar(120));
  cv::RNG rng(static_cast<uint64_t>(seed));
  for (int i = 0; i < 150; ++i)
    cv::circle(img, {rng.uniform(0, 720), rng.uniform(10, 170)}, rng.uniform(3, 10),
               cv::Scalar(rng.uniform(0, 256)), cv::FILLED, cv::LINE_AA);
  return img;
}

TEST(HomingDatasetTest, NamesGiveColumnAndRowAndOtherFilesAreIgnored) {
  const std::string dir = FreshDir("layout");
  // x = column, y = row: 3 columns, 2 rows, three cells present.
  ASSERT_TRUE(cv::imwrite(dir + "/0_0.pgm", Pattern(1)));
  ASSERT_TRUE(cv::imwrite(dir + "/2_1.pgm", Pattern(2)));
  ASSERT_TRUE(cv::imwrite(dir + "/1_0.pgm", Pattern(3)));
  std::ofstream(dir + "/README.txt") << "not a panorama\n";
  ASSERT_TRUE(cv::imwrite(dir + "/a_b.pgm", Pattern(4)));  // not <x>_<y>
  ASSERT_TRUE(cv::imwrite(dir + "/1_1.png", Pattern(5)));  // not .pgm
  const PanoramaGeometry g = PanoramaGeometry::Vardy(720, 180, -0.40, 0.55);
  FeatureOptions fo;
  fo.band_min_elevation_rad = g.min_elevation_rad;
  fo.band_max_elevation_rad = g.max_elevation_rad;
  int cols = 0, rows = 0;
  auto views = ReadDataset(dir, g, fo, cols, rows);
  ASSERT_TRUE(views.ok()) << views.status().message();
  EXPECT_EQ(cols, 3);
  EXPECT_EQ(rows, 2);
  ASSERT_EQ(views->cells.size(), 6u);
  const bool expect[6] = {true, true, false, false, false, true};  // row-major
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(views->cells[i].present, expect[i]) << i;
    if (expect[i]) {
      EXPECT_GT(views->cells[i].features.size(), 20u) << i;
    }
  }
  EXPECT_EQ(views->skipped, 3);
  // Cell (2,1) holds the image of 2_1.pgm: its features are those of Pattern(2).
  auto fx = FeatureExtractor::Create(fo);
  ASSERT_TRUE(fx.ok());
  auto direct = fx->Extract(Pattern(2), g);
  ASSERT_TRUE(direct.ok());
  EXPECT_EQ(direct->size(), views->cells[5].features.size());
}

TEST(HomingDatasetTest, BadDirectoriesAndFilesAreErrorsThatNameThem) {
  const PanoramaGeometry g = PanoramaGeometry::Vardy(720, 180, -0.40, 0.55);
  int cols = -1, rows = -1;
  auto missing = ReadDataset("/nonexistent/omninav", g, FeatureOptions{}, cols, rows);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("/nonexistent/omninav"), std::string::npos);

  const std::string empty = FreshDir("empty");
  auto none = ReadDataset(empty, g, FeatureOptions{}, cols, rows);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("no <x>_<y>.pgm"), std::string::npos);

  const std::string corrupt = FreshDir("corrupt");
  std::ofstream(corrupt + "/0_0.pgm") << "P5 garbage";
  auto bad = ReadDataset(corrupt, g, FeatureOptions{}, cols, rows);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("0_0.pgm"), std::string::npos);

  const std::string huge = FreshDir("huge");
  ASSERT_TRUE(cv::imwrite(huge + "/99999999999999999999_0.pgm", Pattern(1)));
  auto big = ReadDataset(huge, g, FeatureOptions{}, cols, rows);
  ASSERT_FALSE(big.ok());
  EXPECT_NE(big.status().message().find("too large"), std::string::npos);
}

}  // namespace
}  // namespace omninav::bench
