#include "daemon/services/localize.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "daemon/services/observation.h"
#include "nav/localization/acceptance.h"

namespace omninav::services {

sm::LocalizationInput LocalizeView(uint32_t request_id, const FeatureSet& cur,
                                   std::span<const NodeView> nodes, std::span<const EdgeView> edges,
                                   const LocalizeOptions& options) {
  sm::LocalizationInput li;
  li.request_id = request_id;
  // Every node matched; the decision is nav/localization's (the paper's 0.7 rule on the ratios'
  // confidence bounds, a feature floor), so the daemon and the large-map localizer cannot differ.
  struct Cand {
    localization::Candidate c;
    size_t i;
  };
  std::vector<Cand> c;
  c.reserve(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].features == nullptr) continue;
    const Observation o = Observe(cur, *nodes[i].features);
    localization::Candidate k;
    k.node = nodes[i].id;
    k.ratio = o.positive >= options.min_positive_matches ? o.ratio : 0.0;
    k.positive_matches = o.positive;
    k.node_features = static_cast<int>(nodes[i].features->size());
    k.rotation_rad = o.rotation_rad;
    c.push_back({k, i});
  }
  std::stable_sort(c.begin(), c.end(),
                   [](const Cand& a, const Cand& b) { return a.c.ratio > b.c.ratio; });
  if (c.empty() || c[0].c.ratio <= 0) return li;
  std::vector<localization::Candidate> ranked;
  for (size_t k = 0; k < c.size() && k < 2; ++k) ranked.push_back(c[k].c);
  const localization::Acceptance verdict =
      localization::Decide(ranked, {.accept_ratio = options.max_ratio_second_to_best,
                                    .min_positive_matches = options.min_positive_matches,
                                    .min_node_features = options.min_node_features,
                                    .confidence_z = options.confidence_z});
  li.ratio = static_cast<float>(verdict.second_over_best);
  li.accepted = verdict.accepted;
  const NodeView& best = nodes[c[0].i];
  li.node = best.id;
  li.node_pose = best.map_pose;
  li.rotation_rad = static_cast<float>(c[0].c.rotation_rad);
  li.rotation_valid = true;
  for (size_t k = 0; k < c.size() && k < sm::kMaxCandidates; ++k) {
    li.candidates[k] = nodes[c[k].i].id;
    li.num_candidates = static_cast<uint8_t>(k + 1);
  }
  if (!li.accepted && li.num_candidates >= 2) {
    const uint32_t a = li.candidates[0], b = li.candidates[1];
    const sm::Pose2 pa = nodes[c[0].i].map_pose, pb = nodes[c[1].i].map_pose;
    li.best_two_adjacent =
        std::hypot(pa.x_m - pb.x_m, pa.y_m - pb.y_m) <= options.same_place_m ||
        std::any_of(edges.begin(), edges.end(), [&](const EdgeView& e) {
          return (e.first == a && e.second == b) || (e.first == b && e.second == a);
        });
  }
  return li;
}

}  // namespace omninav::services
