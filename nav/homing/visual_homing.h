// VisualHoming: the vision step of pose stabilization and of node validation, stage by stage —
// raw image -> panorama -> features (per frame), then current vs goal features -> matches ->
// positive matches -> home vector + waypoint score. The stages are public so the daemon can time
// them and the bench can cache features per grid cell.
//
// Thread-safety: one VisualHoming per thread (it owns a SIFT extractor). Compare() is const and
// may run on any thread that owns the object.
#pragma once

#include <string>
#include <vector>

#include "drivers/base/status.h"
#include "drivers/camera/omni_calibration.h"
#include "nav/homing/home_vector.h"
#include "nav/homing/ibvs_homing.h"
#include "nav/homing/scale_homing.h"
#include "nav/homing/waypoint_score.h"
#include "nav/vision/feature_extractor.h"
#include "nav/vision/matcher.h"
#include "nav/vision/outlier_rejection.h"
#include "nav/vision/panorama.h"

namespace omninav {

enum class HomingMethod { kScale, kIbvs };

struct VisualHomingOptions {
  PanoramaOptions panorama;
  FeatureOptions features;
  MatchOptions matching;
  RejectionOptions rejection;
  HomingMethod method = HomingMethod::kScale;
  ScaleHomingOptions scale;
  IbvsOptions ibvs;
  WaypointScoreOptions score;
};

struct HomingObservation {
  size_t current_features = 0, goal_features = 0;
  size_t matches = 0;           // after ratio test and cross-check
  size_t positive_matches = 0;  // after geometric rejection
  double matching_ratio = 0;    // positive / goal features
  double rotation_rad = 0;      // from the rejection's rotation consensus
  bool has_vector = false;
  HomeVector home;      // valid when has_vector
  WaypointScore score;  // of the positive matches' current bearings
  std::vector<Correspondence> correspondences;
  std::string reason;  // why there is no vector, else ""
};

class VisualHoming {
 public:
  static Result<VisualHoming> Create(const OmniCalibration& calibration,
                                     const VisualHomingOptions& options = {});

  // Raw catadioptric image -> panorama (CV_8UC1).
  Status Unwrap(const cv::Mat& raw, cv::Mat& panorama) const;
  // Panorama -> features (band-limited SIFT).
  Result<FeatureSet> Extract(const cv::Mat& panorama);
  // Both.
  Result<FeatureSet> Features(const cv::Mat& raw);
  // Current vs goal. Never fails: no features / no matches / everything rejected give
  // has_vector = false with the reason.
  HomingObservation Compare(const FeatureSet& current, const FeatureSet& goal) const;
  // Homing only, from given positive matches (the caller timed the earlier stages).
  HomingObservation Home(const FeatureSet& current, const FeatureSet& goal,
                         const RejectionResult& rejected, size_t matches) const;

  const PanoramaGeometry& geometry() const { return unwrapper_.geometry(); }
  const VisualHomingOptions& options() const { return options_; }

 private:
  VisualHoming(Unwrapper u, FeatureExtractor f, VisualHomingOptions o)
      : unwrapper_(std::move(u)), extractor_(std::move(f)), options_(std::move(o)) {}
  Unwrapper unwrapper_;
  FeatureExtractor extractor_;
  VisualHomingOptions options_;
};

}  // namespace omninav
