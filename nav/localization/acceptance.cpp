#include "nav/localization/acceptance.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace omninav::localization {

namespace {
std::string Num(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}
}  // namespace

double RatioBound(size_t positives, size_t trials, double z, bool upper) {
  if (trials == 0) return 0.0;
  const double n = static_cast<double>(trials);
  const double p = std::min(1.0, static_cast<double>(positives) / n);
  if (!(z > 0)) return p;
  if (positives == 0 && !upper) return 0.0;  // exactly, not a rounding residue
  const double z2 = z * z;
  const double centre = p + z2 / (2 * n);
  const double half = z * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n));
  const double bound = (upper ? centre + half : centre - half) / (1 + z2 / n);
  return std::clamp(bound, 0.0, 1.0);
}

Acceptance Decide(const std::vector<Candidate>& ranked, const AcceptanceOptions& options) {
  Acceptance a;
  if (ranked.empty()) {
    a.reason = "no candidate node";
    return a;
  }
  const Candidate& best = ranked[0];
  const Candidate* second = ranked.size() > 1 ? &ranked[1] : nullptr;
  const double r_second = second ? second->ratio : 0.0;
  a.second_over_best = best.ratio > 0 ? r_second / best.ratio : 0.0;
  auto bound = [&](const Candidate& c, bool upper) {
    return RatioBound(static_cast<size_t>(std::max(0, c.positive_matches)),
                      static_cast<size_t>(std::max(0, c.node_features)), options.confidence_z,
                      upper);
  };
  const double best_low = bound(best, false);
  const double second_high = second ? bound(*second, true) : 0.0;
  a.second_over_best_bound = best_low > 0 ? second_high / best_low : 0.0;
  if (best.node_features < options.min_node_features) {
    a.reason = "the best node has too few features to be judged (" +
               std::to_string(best.node_features) + " < " +
               std::to_string(options.min_node_features) + ")";
  } else if (best.positive_matches < options.min_positive_matches) {
    a.reason = "too few positive matches at the best node (" +
               std::to_string(best.positive_matches) + " < " +
               std::to_string(options.min_positive_matches) + ")";
  } else if (!(best_low > 0) || a.second_over_best_bound > options.accept_ratio) {
    a.reason = "ambiguous: r_second / r_best = " + Num(a.second_over_best, 3) + ", " +
               Num(a.second_over_best_bound, 3) + " within the ratios' error > " +
               Num(options.accept_ratio, 2);
  } else {
    a.accepted = true;
    a.reason = "accepted: r_second / r_best = " + Num(a.second_over_best, 3) + ", " +
               Num(a.second_over_best_bound, 3) +
               " within the ratios' error <= " + Num(options.accept_ratio, 2);
  }
  return a;
}

}  // namespace omninav::localization
