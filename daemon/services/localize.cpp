#include "daemon/services/localize.h"

#include <algorithm>
#include <vector>

#include "daemon/services/observation.h"

namespace omninav::services {

sm::LocalizationInput LocalizeView(uint32_t request_id, const FeatureSet& cur,
                                   std::span<const NodeView> nodes, std::span<const EdgeView> edges,
                                   const LocalizeOptions& options) {
  sm::LocalizationInput li;
  li.request_id = request_id;
  struct Cand {
    double ratio;
    size_t i;
    double rot;
  };
  std::vector<Cand> c;
  c.reserve(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].features == nullptr) continue;
    const Observation o = Observe(cur, *nodes[i].features);
    c.push_back({o.positive >= options.min_positive_matches ? o.ratio : 0.0, i, o.rotation_rad});
  }
  std::sort(c.begin(), c.end(), [](const Cand& a, const Cand& b) { return a.ratio > b.ratio; });
  if (c.empty() || c[0].ratio <= 0) return li;
  const double second = c.size() > 1 ? c[1].ratio : 0.0;
  li.ratio = static_cast<float>(second / c[0].ratio);
  li.accepted = li.ratio <= static_cast<float>(options.max_ratio_second_to_best);
  const NodeView& best = nodes[c[0].i];
  li.node = best.id;
  li.node_pose = best.map_pose;
  li.rotation_rad = static_cast<float>(c[0].rot);
  li.rotation_valid = true;
  for (size_t k = 0; k < c.size() && k < sm::kMaxCandidates; ++k) {
    li.candidates[k] = nodes[c[k].i].id;
    li.num_candidates = static_cast<uint8_t>(k + 1);
  }
  if (!li.accepted && li.num_candidates >= 2) {
    const uint32_t a = li.candidates[0], b = li.candidates[1];
    li.best_two_adjacent = std::any_of(edges.begin(), edges.end(), [&](const EdgeView& e) {
      return (e.first == a && e.second == b) || (e.first == b && e.second == a);
    });
  }
  return li;
}

}  // namespace omninav::services
