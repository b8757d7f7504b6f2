// Scale-only homing (paper Eq. 1).
//
// The paper's sum (vx, vy) = sum_i lambda_i (s_i - s_i*) (cos b_i, sin b_i) is the *error*
// direction: a landmark that looks bigger now than at home (s > s*) is closer than it was, so the
// robot must move away from it. The command is therefore v = -gain * sum_i w_i u(b_i) with w_i a
// function of the scale change (homing.md, Eq. 1):
//   kDifference: w = s* (r - 1), r = s/s* clamped to [2^-c, 2^c]  (the paper's s - s*, bounded)
//   kLogRatio:   w = clamp(ln(s/s*), -c ln2, c ln2)               (symmetric in approach/retreat)
//   kSign:       w = sign(ln(s/s*)), 0 inside the dead band          (HiSS-style, sign only)
// Clamping the ratio makes a SIFT octave confusion (a factor 2 in size) count no more than a real
// factor-2 change, so one bad match cannot dominate.
//
// Confidence = support (n / 40, capped at 1) x coherence (|sum w u| / sum |w|): 1 when many
// landmarks agree on one direction, 0 when their pulls cancel.
//
// Thread-safety: pure function; any thread.
#pragma once

#include <span>

#include "drivers/base/status.h"
#include "nav/homing/home_vector.h"
#include "nav/homing/scale_change.h"
#include "nav/vision/outlier_rejection.h"

namespace omninav {

enum class ScaleWeighting { kDifference, kLogRatio, kSign };

struct ScaleHomingOptions {
  ScaleWeighting weighting = ScaleWeighting::kSign;
  double max_abs_log2_ratio = 1.0;  // c above: clamp to one octave
  double sign_dead_band_log = 0.0;  // |ln r| below this counts as "unchanged" for kSign
  double gain = 1.0;
  size_t min_correspondences = 3;
  // ln(s/s*) from elevations where both are at least this far off the horizon (rad), else from
  // SIFT sizes (scale_change.h); <= 0: SIFT sizes only, as in the paper.
  double elevation_scale_min_rad = 0.0;
};

// Fewer than min_correspondences usable pairs -> ENODATA with the reason.
Result<HomeVector> ScaleHoming(std::span<const Correspondence> pairs,
                               const ScaleHomingOptions& options = {});

}  // namespace omninav
