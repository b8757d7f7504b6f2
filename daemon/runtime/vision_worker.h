// VisionWorker: omninavd's vision thread. For every frame of the omnidirectional camera (any
// FrameSource: V4L2 on the robot, the rendered camera in simulation): panorama -> SIFT features
// (services::PanoramaFeatures), then
//   * matched against the node the state machine targets (ControlView::vision_target_node)
//     -> Latest<VisualInput> (the homing observation, stamped with the frame's exposure time);
//   * a pending kLocalize is answered against every taught node -> Latest<LocalizationInput>;
//   * a pending kStoreNode hands this view to the storage thread (StorageJob kStore);
//   * the newest node is scored (Eq. 3) from the first view >= score_distance_m away from it
//     (StorageJob kScore), and the score is shown in status (VisionStatus).
//
// Thread-safety: Run() on the vision thread; RequestStop() from any thread. `frame_done` (if
// set) runs on the vision thread after each frame's results are published (simulation lockstep).
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "daemon/runtime/node_catalog.h"
#include "daemon/runtime/perception.h"
#include "daemon/services/panorama_features.h"
#include "drivers/camera/frame_source.h"

namespace omninav {

class VisionWorker {
 public:
  struct Options {
    double score_distance_m = 0.3;
    double min_waypoint_score = 4.436;        // 0.8 ln 256 (homing.md)
    std::function<std::string()> light_name;  // capture conditions for stored nodes
    std::function<void()> frame_done;
  };
  VisionWorker(Perception& p, const NodeCatalog& catalog, FrameSource& source,
               services::PanoramaFeatures features, Options options)
      : p_(p),
        catalog_(catalog),
        source_(source),
        features_(std::move(features)),
        opt_(std::move(options)) {}

  void Run();
  void RequestStop() { stop_.store(true, std::memory_order_release); }
  uint64_t frames() const { return frames_.load(std::memory_order_relaxed); }

 private:
  void Process(const Frame& frame);

  Perception& p_;
  const NodeCatalog& catalog_;
  FrameSource& source_;
  services::PanoramaFeatures features_;
  Options opt_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> frames_{0};
  std::vector<sm::Effect> stores_;
  uint32_t localize_request_ = 0;
  // The newest stored node waiting for its validation view.
  bool score_pending_ = false;
  uint64_t score_after_version_ = 0;
  sm::Pose2 score_from_;
  VisionStatus status_{};
  // The node matched last, so a change of target is logged once with what it first saw (an
  // integrator reading the journal sees which node the robot homes on and whether it matches).
  uint32_t logged_target_ = sm::kNoNode;
};

}  // namespace omninav
