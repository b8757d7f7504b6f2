#include "nav/homing/visual_homing.h"

namespace omninav {

Result<VisualHoming> VisualHoming::Create(const OmniCalibration& calibration,
                                          const VisualHomingOptions& options) {
  auto u = Unwrapper::Create(calibration, options.panorama);
  if (!u.ok()) return u.take_status();
  auto f = FeatureExtractor::Create(options.features);
  if (!f.ok()) return f.take_status();
  return VisualHoming(std::move(*u), std::move(*f), options);
}

Status VisualHoming::Unwrap(const cv::Mat& raw, cv::Mat& panorama) const {
  return unwrapper_.Unwrap(raw, panorama);
}

Result<FeatureSet> VisualHoming::Extract(const cv::Mat& panorama) {
  return extractor_.Extract(panorama, unwrapper_.geometry());
}

Result<FeatureSet> VisualHoming::Features(const cv::Mat& raw) {
  cv::Mat pano;
  if (Status s = Unwrap(raw, pano); !s.ok()) return s;
  return Extract(pano);
}

HomingObservation VisualHoming::Compare(const FeatureSet& current, const FeatureSet& goal) const {
  auto m = MatchFeatures(current, goal, options_.matching);
  if (!m.ok()) {
    HomingObservation o;
    o.current_features = current.size();
    o.goal_features = goal.size();
    o.reason = m.status().message();
    o.score = ScoreWaypoint({}, options_.score);
    return o;
  }
  const RejectionResult r = RejectOutliers(current, goal, *m, options_.rejection);
  return Home(current, goal, r, m->size());
}

HomingObservation VisualHoming::Home(const FeatureSet& current, const FeatureSet& goal,
                                     const RejectionResult& rejected, size_t matches) const {
  HomingObservation o;
  o.current_features = current.size();
  o.goal_features = goal.size();
  o.matches = matches;
  o.positive_matches = rejected.inliers.size();
  o.matching_ratio = MatchingRatio(o.positive_matches, goal.size());
  o.rotation_rad = rejected.rotation_rad;
  o.correspondences = MakeCorrespondences(current, goal, rejected.inliers);
  std::vector<double> bearings;
  bearings.reserve(o.correspondences.size());
  for (const Correspondence& c : o.correspondences) bearings.push_back(c.bearing_rad);
  o.score = ScoreWaypoint(bearings, options_.score);
  if (current.empty() || goal.empty()) {
    o.reason = current.empty() ? "no features in the current view" : "goal has no features";
    return o;
  }
  if (o.correspondences.empty()) {
    o.reason = rejected.reason.empty() ? "no positive matches" : rejected.reason;
    return o;
  }
  Result<HomeVector> h = options_.method == HomingMethod::kScale
                             ? ScaleHoming(o.correspondences, options_.scale)
                             : IbvsHoming(o.correspondences, options_.ibvs, rejected.rotation_rad);
  if (!h.ok()) {
    o.reason = h.status().message();
    return o;
  }
  o.home = *h;
  if (!o.home.rotation_rad) o.home.rotation_rad = rejected.rotation_rad;
  o.has_vector = true;
  return o;
}

}  // namespace omninav
