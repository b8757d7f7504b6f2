#include "nav/homing/scale_homing.h"

#include <algorithm>
#include <cmath>

namespace omninav {

Result<HomeVector> ScaleHoming(std::span<const Correspondence> pairs,
                               const ScaleHomingOptions& options) {
  if (!(options.max_abs_log2_ratio > 0) || !(options.gain > 0) ||
      !(options.sign_dead_band_log >= 0))
    return Status::Invalid("scale homing: clamp, gain and dead band must be positive");
  double sx = 0, sy = 0, sum_abs = 0;
  size_t used = 0;
  for (const Correspondence& p : pairs) {
    if (!(p.scale > 0 && p.ref_scale > 0) || !std::isfinite(p.bearing_rad)) continue;
    const double log_ratio =
        LogScaleChange(p, {options.elevation_scale_min_rad, options.max_abs_log2_ratio});
    double w = 0;
    switch (options.weighting) {
      case ScaleWeighting::kDifference:
        w = p.ref_scale * (std::exp(log_ratio) - 1.0);
        break;
      case ScaleWeighting::kLogRatio:
        w = log_ratio;
        break;
      case ScaleWeighting::kSign:
        w = std::abs(log_ratio) <= options.sign_dead_band_log ? 0.0 : (log_ratio > 0 ? 1.0 : -1.0);
        break;
    }
    ++used;
    sx += w * std::cos(p.bearing_rad);
    sy += w * std::sin(p.bearing_rad);
    sum_abs += std::abs(w);
  }
  if (used < std::max<size_t>(1, options.min_correspondences))
    return Status(ENODATA, "scale homing: " + std::to_string(used) +
                               " usable correspondences, need " +
                               std::to_string(options.min_correspondences));
  HomeVector h;
  h.vx = -options.gain * sx;
  h.vy = -options.gain * sy;
  h.correspondences = used;
  // Every scale unchanged: we are at the goal, and all landmarks agree on it.
  const double coherence = sum_abs > 0 ? std::hypot(sx, sy) / sum_abs : 1.0;
  h.confidence = SupportFactor(used) * coherence;
  return h;
}

}  // namespace omninav
