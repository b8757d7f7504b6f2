// IBVS homing with scale and bearing (paper Eq. 2).
//
// Per correspondence, a log-scale row and a bearing row of the interaction matrix, at the current
// bearing b and an assumed range d (homing.md derives them for planar motion, landmark CCW from
// the nose):
//   d(ln s)/dt = (cos b vx + sin b vy) / d          L_s = [cos b / d,  sin b / d,  0]
//   db/dt      = (sin b vx - cos b vy) / d - w       L_b = [sin b / d, -cos b / d, -1]
// (The paper writes the scale row for s itself, s cos b / d; dividing by s gives the log row,
// which is the same row for a landmark at any scale and keeps octave confusions bounded by the
// clamp.) Error e = [clamp(ln(s/s*)); wrap(b - b* + rotation_prior)] and (vx, vy, w) = -gain L+ e,
// L+ from Eigen's complete orthogonal decomposition. d is unknown; one constant for all landmarks
// keeps every row's sign right while d > 0 (the paper uses stored quantities the same way).
//
// rotation_prior_rad (e.g. the outlier rejection's rotation estimate) de-rotates the bearing
// error so the linearisation holds after a large turn; the returned rotation_rad is the prior
// plus the residual rotation the solve finds.
//
// Confidence = support (n / 40, capped) x share of the (weighted) error the 3-DOF motion explains.
//
// Thread-safety: pure function; any thread.
#pragma once

#include <span>

#include "drivers/base/status.h"
#include "nav/homing/home_vector.h"
#include "nav/homing/scale_change.h"
#include "nav/vision/outlier_rejection.h"

namespace omninav {

struct IbvsOptions {
  double assumed_range_m = 2.0;
  double scale_row_weight = 1.0;
  double bearing_row_weight = 1.0;
  double max_abs_log2_ratio = 1.0;
  double gain = 1.0;
  size_t min_correspondences = 3;
  // Robust solve: iteratively reweighted least squares with Cauchy weights 1 / (1 + (r / c)^2)
  // per row, c = robust_bearing_rad for bearing rows and robust_log_scale for scale rows. The
  // geometric rejection keeps every match within its parallax window, so a wrong match can still
  // sit 40 deg off; least squares would let it pull the vector, the reweighting fades it. 0 = plain
  // least squares.
  int robust_iterations = 5;
  // Scale error from elevations where both are at least this far off the horizon (rad), else from
  // SIFT sizes (scale_change.h says why); <= 0: SIFT sizes only, as in the paper. 0.08 rad (4.6
  // deg, ~15 panorama rows off the horizon) keeps the ill-conditioned near-horizon ratios out.
  // Both defaults (robust 5, 0.08) halved the median AE in the small world and the office
  // (README, "Vision and homing").
  double elevation_scale_min_rad = 0.08;
  double robust_bearing_rad = 0.10;
  double robust_log_scale = 0.30;
};

// Fewer than min_correspondences usable pairs -> ENODATA; bad options -> EINVAL.
Result<HomeVector> IbvsHoming(std::span<const Correspondence> pairs,
                              const IbvsOptions& options = {}, double rotation_prior_rad = 0.0);

}  // namespace omninav
