#include "nav/homing/ibvs_homing.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

#include "nav/vision/angles.h"

namespace omninav {

Result<HomeVector> IbvsHoming(std::span<const Correspondence> pairs, const IbvsOptions& options,
                              double rotation_prior_rad) {
  if (!(options.assumed_range_m > 0) || !(options.gain > 0) || !(options.max_abs_log2_ratio > 0) ||
      !(options.scale_row_weight >= 0) || !(options.bearing_row_weight >= 0) ||
      options.scale_row_weight + options.bearing_row_weight <= 0 ||
      !std::isfinite(rotation_prior_rad) || options.robust_iterations < 0 ||
      !(options.robust_bearing_rad > 0) || !(options.robust_log_scale > 0))
    return Status::Invalid("ibvs: range, gain and clamp must be positive, weights >= 0");
  std::vector<const Correspondence*> usable;
  usable.reserve(pairs.size());
  for (const Correspondence& p : pairs)
    if (p.scale > 0 && p.ref_scale > 0 && std::isfinite(p.bearing_rad) &&
        std::isfinite(p.ref_bearing_rad))
      usable.push_back(&p);
  const size_t n = usable.size();
  if (n < std::max<size_t>(1, options.min_correspondences))
    return Status(ENODATA, "ibvs: " + std::to_string(n) + " usable correspondences, need " +
                               std::to_string(options.min_correspondences));

  const double inv_d = 1.0 / options.assumed_range_m;
  const ScaleChangeOptions scale_change{options.elevation_scale_min_rad,
                                        options.max_abs_log2_ratio};
  const double ws = options.scale_row_weight, wb = options.bearing_row_weight;
  Eigen::MatrixXd L(2 * n, 3);
  Eigen::VectorXd e(2 * n);
  for (size_t i = 0; i < n; ++i) {
    const Correspondence& p = *usable[i];
    const double cb = std::cos(p.bearing_rad), sb = std::sin(p.bearing_rad);
    const Eigen::Index r = static_cast<Eigen::Index>(2 * i);
    L.row(r) << ws * cb * inv_d, ws * sb * inv_d, 0.0;
    e(r) = ws * LogScaleChange(p, scale_change);
    L.row(r + 1) << wb * sb * inv_d, -wb * cb * inv_d, -wb;
    e(r + 1) = wb * WrapPi(p.bearing_rad - p.ref_bearing_rad + rotation_prior_rad);
  }
  Eigen::Vector3d x = Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(L).solve(e);
  if (!x.allFinite()) return Status(EDOM, "ibvs: interaction matrix solve gave non-finite values");
  // IRLS: rows scaled by sqrt(w) so the weighted normal equations are those of the scaled system.
  Eigen::VectorXd sw = Eigen::VectorXd::Ones(2 * static_cast<Eigen::Index>(n));
  for (int it = 0; it < options.robust_iterations; ++it) {
    const Eigen::VectorXd r = L * x - e;
    for (Eigen::Index k = 0; k < r.size(); ++k) {
      // Residuals are compared unweighted by the row weights (ws, wb scale both r and c).
      const double row_w = (k % 2 == 0) ? ws : wb;
      const double c_k = (k % 2 == 0 ? options.robust_log_scale : options.robust_bearing_rad);
      const double u = row_w > 0 ? r(k) / (row_w * c_k) : 0.0;
      sw(k) = std::sqrt(1.0 / (1.0 + u * u));
    }
    const Eigen::MatrixXd Lw = sw.asDiagonal() * L;
    const Eigen::VectorXd ew = sw.asDiagonal() * e;
    const Eigen::Vector3d next =
        Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(Lw).solve(ew);
    if (!next.allFinite()) break;  // keep the last finite solve
    x = next;
  }

  HomeVector h;
  h.vx = -options.gain * x(0);
  h.vy = -options.gain * x(1);
  // L x = e models the error the robot's displacement caused: x(2) is how far it has turned
  // (CCW) beyond the prior.
  h.rotation_rad = WrapPi(rotation_prior_rad + x(2));
  h.correspondences = n;
  const Eigen::VectorXd ew = sw.asDiagonal() * e;
  const double e_norm = ew.norm();
  const double explained =
      e_norm > 1e-12 ? std::clamp(1.0 - (sw.asDiagonal() * (L * x) - ew).norm() / e_norm, 0.0, 1.0)
                     : 1.0;
  h.confidence = SupportFactor(n) * explained;
  return h;
}

}  // namespace omninav
