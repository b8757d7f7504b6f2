#include "nav/vision/outlier_rejection.h"

#include <cmath>

namespace omninav {

RejectionResult RejectOutliers(const FeatureSet& current, const FeatureSet& reference,
                               const std::vector<FeatureMatch>& matches,
                               const RejectionOptions& options) {
  RejectionResult r;
  r.candidates = matches.size();
  if (matches.empty()) {
    r.reason = "no descriptor matches";
    return r;
  }
  // Candidates: valid indices, finite values, plausible scale change.
  std::vector<FeatureMatch> kept;
  std::vector<double> diff;
  kept.reserve(matches.size());
  diff.reserve(matches.size());
  for (const FeatureMatch& m : matches) {
    if (m.current < 0 || m.reference < 0 ||
        static_cast<size_t>(m.current) >= current.features.size() ||
        static_cast<size_t>(m.reference) >= reference.features.size())
      continue;
    const Feature& c = current.features[static_cast<size_t>(m.current)];
    const Feature& g = reference.features[static_cast<size_t>(m.reference)];
    if (!(c.scale > 0 && g.scale > 0) || !std::isfinite(c.bearing_rad) ||
        !std::isfinite(g.bearing_rad))
      continue;
    if (std::abs(std::log2(static_cast<double>(c.scale) / static_cast<double>(g.scale))) >
        options.max_abs_log2_scale_ratio)
      continue;
    kept.push_back(m);
    diff.push_back(WrapPi(static_cast<double>(c.bearing_rad) - static_cast<double>(g.bearing_rad)));
  }
  if (kept.empty()) {
    r.reason = "every match failed the scale-consistency check";
    return r;
  }
  // Exhaustive 1-parameter consensus. The rotation is the mode of the bearing differences: the
  // centre (among the candidates' own differences) of the densest narrow window, a quarter of the
  // inlier window; ties go to the smaller summed residual. Parallax spreads true matches around
  // the mode (far landmarks and those along the motion barely move), so the inliers are then
  // everything within the full window of the mode.
  const double thr = options.max_bearing_residual_rad;
  const double mode_width = thr / 4;
  size_t best_count = 0;
  double best_cost = 0, best_center = 0;
  for (size_t i = 0; i < diff.size(); ++i) {
    size_t count = 0;
    double cost = 0;
    for (double d : diff) {
      const double res = std::abs(WrapPi(d - diff[i]));
      if (res <= mode_width) {
        ++count;
        cost += res;
      }
    }
    if (count > best_count || (count == best_count && cost < best_cost)) {
      best_count = count;
      best_cost = cost;
      best_center = diff[i];
    }
  }
  if (best_count < static_cast<size_t>(std::max(1, options.min_inliers))) {
    r.reason = "no rotation consensus (" + std::to_string(best_count) + " of " +
               std::to_string(kept.size()) + " matches agree)";
    return r;
  }
  // Refine the mode by the circular mean of its narrow window, then take the inliers.
  auto circular_mean = [&](double around, double width) {
    double sx = 0, sy = 0;
    for (double d : diff) {
      if (std::abs(WrapPi(d - around)) <= width) {
        sx += std::cos(d);
        sy += std::sin(d);
      }
    }
    return (sx == 0 && sy == 0) ? around : std::atan2(sy, sx);
  };
  const double center = circular_mean(circular_mean(best_center, mode_width), mode_width);
  for (size_t i = 0; i < diff.size(); ++i)
    if (std::abs(WrapPi(diff[i] - center)) <= thr) r.inliers.push_back(kept[i]);
  if (r.inliers.empty()) {
    r.reason = "no rotation consensus";
    return r;
  }
  r.rotation_rad = WrapPi(-center);  // bearings decrease by the robot's CCW rotation
  return r;
}

std::vector<Correspondence> MakeCorrespondences(const FeatureSet& current,
                                                const FeatureSet& reference,
                                                const std::vector<FeatureMatch>& matches) {
  std::vector<Correspondence> out;
  out.reserve(matches.size());
  for (const FeatureMatch& m : matches) {
    if (m.current < 0 || m.reference < 0 ||
        static_cast<size_t>(m.current) >= current.features.size() ||
        static_cast<size_t>(m.reference) >= reference.features.size())
      continue;
    const Feature& c = current.features[static_cast<size_t>(m.current)];
    const Feature& g = reference.features[static_cast<size_t>(m.reference)];
    out.push_back({c.bearing_rad, g.bearing_rad, c.scale, g.scale, c.elevation_rad, g.elevation_rad,
                   c.octave, g.octave});
  }
  return out;
}

}  // namespace omninav
