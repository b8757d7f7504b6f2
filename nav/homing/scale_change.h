// How much nearer a matched landmark is now than at the goal, as ln(d* / d), for both homing
// methods.
//
// The SIFT size ratio s / s* measures it directly (a size behaves like 1 / range) but coarsely:
// sizes come from a pyramid with a few levels per octave and jitter by 10-20 % between views, and
// an octave confusion doubles them. A landmark off the horizon carries a second, much finer
// measure: its elevation el satisfies tan(el) = height / range for its (unknown, fixed) height
// above the mirror, so ln(tan el / tan el*) = ln(d* / d) as well, and elevations are as precise as
// the panorama's rows (about 0.3 deg): at el = 0.2 rad that is ~0.03 in log units, against ~0.15
// for SIFT sizes. Near the horizon the ratio of tangents is ill-conditioned, and a landmark that
// crossed it changed sign, so those keep the SIFT ratio.
//
// Thread-safety: pure functions; any thread.
#pragma once

#include <algorithm>
#include <cmath>

#include "nav/vision/outlier_rejection.h"

namespace omninav {

struct ScaleChangeOptions {
  // Use ln(tan el / tan el*) where both |el| >= this (rad); <= 0 never (SIFT sizes only).
  double min_abs_elevation_rad = 0.0;
  double max_abs_log2_ratio = 1.0;  // clamp, in octaves
};

// Clamped ln(d* / d); 0 when neither measure is usable (non-positive sizes, non-finite values).
inline double LogScaleChange(const Correspondence& p, const ScaleChangeOptions& o) {
  const double c = o.max_abs_log2_ratio * std::log(2.0);
  double r = 0;
  const double e = p.elevation_rad, e0 = p.ref_elevation_rad;
  if (o.min_abs_elevation_rad > 0 && std::isfinite(e) && std::isfinite(e0) &&
      std::abs(e) >= o.min_abs_elevation_rad && std::abs(e0) >= o.min_abs_elevation_rad &&
      (e > 0) == (e0 > 0) && std::abs(e) < 1.5 && std::abs(e0) < 1.5) {
    r = std::log(std::tan(e) / std::tan(e0));
  } else if (p.scale > 0 && p.ref_scale > 0 && std::isfinite(p.scale) &&
             std::isfinite(p.ref_scale)) {
    r = std::log(p.scale / p.ref_scale);
  }
  if (!std::isfinite(r)) return 0.0;
  return std::clamp(r, -c, c);
}

}  // namespace omninav
