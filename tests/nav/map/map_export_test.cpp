#include "nav/map/map_export.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "nav/map/topo_map.h"
#include "tests/storage/test_util.h"

namespace omninav::map {
namespace {

using storage::testing::MakeNode;
using storage::testing::TempDir;

class MapExportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto m = TopoMap::Open(dir_.file("map.db"), {.create_if_missing = true});
    ASSERT_TRUE(m.ok());
    map_ = std::make_unique<TopoMap>(std::move(*m));
    ASSERT_TRUE(map_->StartMapping(std::nullopt).ok());
    const double pts[][3] = {{0, 0, 0}, {2, 0, 0}, {4, 0.5, 0.3}, {4, 3, 1.6}, {1, 3, 3.1}};
    for (int i = 0; i < 5; ++i) {
      storage::NodeRecord n = MakeNode(static_cast<uint32_t>(i + 1), 30, "p" + std::to_string(i));
      n.pose = {pts[i][0], pts[i][1], pts[i][2]};
      n.score = i * 1.2;
      std::vector<uint8_t> png;
      cv::Mat pano(180, 720, CV_8UC1, cv::Scalar(90 + 20 * i));
      cv::imencode(".png", pano, n.panorama_png);
      ids_.push_back(*map_->AddPlace(n));
    }
    ASSERT_TRUE(map_->Connect(ids_[4], ids_[0]).ok());
    ASSERT_TRUE(map_->SetEdgeBlocked(ids_[1], ids_[2], true).ok());
  }
  TempDir dir_;
  std::unique_ptr<TopoMap> map_;
  std::vector<NodeId> ids_;
};

TEST_F(MapExportTest, DotHasEveryNodeAndEdgeWithBlockedStyled) {
  const std::string dot = ExportDot(map_->graph());
  EXPECT_EQ(dot.rfind("digraph omninav_map {", 0), 0u);
  for (NodeId id : ids_)
    EXPECT_NE(dot.find("n" + std::to_string(id) + " [label=\"p"), std::string::npos);
  size_t arrows = 0;
  for (size_t p = dot.find(" -> "); p != std::string::npos; p = dot.find(" -> ", p + 1)) ++arrows;
  EXPECT_EQ(arrows, map_->graph().edges().size());
  const std::string blocked = "n" + std::to_string(ids_[1]) + " -> n" + std::to_string(ids_[2]);
  const size_t at = dot.find(blocked);
  ASSERT_NE(at, std::string::npos);
  EXPECT_NE(dot.substr(at, dot.find('\n', at) - at).find("style=dashed"), std::string::npos);
  EXPECT_NE(dot.find("pos=\"4.000,3.000!\""), std::string::npos);
}

TEST_F(MapExportTest, FloorPlanAndSvg) {
  const cv::Mat img = DrawFloorPlan(map_->graph());
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.type(), CV_8UC3);
  // 4 m x 3 m at 60 px/m plus margins and legend.
  EXPECT_EQ(img.cols, 560);  // 4 m at 60 px/m + margins = 320, widened for the legend
  EXPECT_EQ(img.rows, 3 * 60 + 80 + 30);
  // The highest-score node (p4 at (1, 3), score 4.8 >= 0.8 ln 256) is drawn green.
  const int row = img.rows - 40 - 3 * 60, col = 40 + 60;
  int green = 0;
  for (int dy = -5; dy <= 5; ++dy)
    for (int dx = -5; dx <= 5; ++dx) {
      const cv::Vec3b c = img.at<cv::Vec3b>(row + dy, col + dx);
      green += c[1] > 200 && c[2] < 80 && c[0] < 80;
    }
  EXPECT_GT(green, 20) << "no green disc around (" << col << ", " << row << ")";
  const std::string svg = ExportSvg(map_->graph());
  size_t circles = 0;
  for (size_t p = svg.find("<circle"); p != std::string::npos; p = svg.find("<circle", p + 1))
    ++circles;
  EXPECT_EQ(circles, 5u);
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);
  if (const char* out = std::getenv("OMNINAV_BUILD_DIR")) {
    std::filesystem::create_directories(std::string(out) + "/test-out");
    cv::imwrite(std::string(out) + "/test-out/map_export_floor_plan.png", img);
  }
}

TEST_F(MapExportTest, NodeReport) {
  auto rep = MakeNodeReport(map_->store(), map_->graph(), ids_[3]);
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_NE(rep->text.find("node " + std::to_string(ids_[3]) + " 'p3'"), std::string::npos);
  EXPECT_NE(rep->text.find("features 30"), std::string::npos);
  EXPECT_NE(rep->json.find("\"histogram_bins\": 256"), std::string::npos);
  EXPECT_EQ(rep->image.cols, 720);
  EXPECT_EQ(rep->image.rows, 180 + 140);
  EXPECT_EQ(MakeNodeReport(map_->store(), map_->graph(), 9999).status().code(), ENOENT);
  if (const char* out = std::getenv("OMNINAV_BUILD_DIR")) {
    std::filesystem::create_directories(std::string(out) + "/test-out");
    cv::imwrite(std::string(out) + "/test-out/map_export_node_report.png", rep->image);
  }
}

}  // namespace
}  // namespace omninav::map
