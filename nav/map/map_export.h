// Map tools: the graph as GraphViz DOT, as a floor-plan drawing (PNG via OpenCV, or SVG), and a
// node report (score, bearing histogram, feature count, capture conditions, thumbnail).
//
// Drawings put nodes at their pose estimates (x east, y north: image y is flipped), edges as
// lines (blocked ones dashed red), and colour nodes by waypoint score on a red -> green scale
// around the paper's threshold 0.8 ln 256 (homing is reliable above it).
//
// Thread-safety: pure functions of their arguments (MakeNodeReport reads the store on the
// caller's thread).
#pragma once

#include <opencv2/core/mat.hpp>

#include <string>

#include "drivers/base/status.h"
#include "nav/map/topo_graph.h"
#include "storage/map_store.h"

namespace omninav::map {

struct DrawOptions {
  double px_per_m = 60;  // scaled down automatically so the image stays <= max_size_px
  int max_size_px = 2400;
  int margin_px = 40;
  bool labels = true;         // node names (only drawn when there are at most 300 nodes)
  double good_score = 4.436;  // 0.8 ln 256
};

std::string ExportDot(const TopoGraph& graph, const DrawOptions& options = {});
cv::Mat DrawFloorPlan(const TopoGraph& graph, const DrawOptions& options = {});
std::string ExportSvg(const TopoGraph& graph, const DrawOptions& options = {});

struct NodeReport {
  std::string text;  // human-readable summary
  std::string json;  // the same as a JSON object
  cv::Mat image;     // thumbnail with keypoints + histogram chart (BGR)
};
Result<NodeReport> MakeNodeReport(storage::MapStore& store, const TopoGraph& graph, NodeId id,
                                  const DrawOptions& options = {});

}  // namespace omninav::map
