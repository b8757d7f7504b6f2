#include "daemon/services/observation.h"

#include "nav/vision/matcher.h"
#include "nav/vision/outlier_rejection.h"

namespace omninav::services {

Observation Observe(const FeatureSet& cur, const FeatureSet& ref) {
  Observation o;
  if (cur.empty() || ref.empty()) return o;
  auto m = MatchFeatures(cur, ref);
  if (!m.ok()) return o;
  const RejectionResult rej = RejectOutliers(cur, ref, *m);
  o.positive = static_cast<int>(rej.inliers.size());
  o.ratio = MatchingRatio(rej.inliers.size(), ref.size());
  o.rotation_rad = rej.rotation_rad;
  if (rej.inliers.empty()) return o;
  o.bearings.reserve(rej.inliers.size());
  for (const FeatureMatch& fm : rej.inliers)
    o.bearings.push_back(cur.features[static_cast<size_t>(fm.current)].bearing_rad);
  const std::vector<Correspondence> pairs = MakeCorrespondences(cur, ref, rej.inliers);
  auto h = IbvsHoming(pairs, IbvsOptions{}, rej.rotation_rad);
  if (h.ok()) o.home = *h;
  return o;
}

sm::VisualInput ToVisualInput(const Observation& o, uint32_t node, Timestamp stamp,
                              int32_t reference_matches) {
  sm::VisualInput v{};
  v.valid = true;
  v.node = node;
  v.node_reference_matches = reference_matches;
  v.positive_matches = o.positive;
  v.match_ratio = static_cast<float>(o.ratio);
  v.stamp = stamp;
  if (o.home) {
    v.home_vx = static_cast<float>(o.home->vx);
    v.home_vy = static_cast<float>(o.home->vy);
    v.rotation_rad = static_cast<float>(o.home->rotation_rad.value_or(o.rotation_rad));
    v.rotation_valid = true;
    v.homing_error = static_cast<float>(o.home->norm());
  } else {
    v.positive_matches = 0;
    v.homing_error = 1.0f;
  }
  return v;
}

}  // namespace omninav::services
