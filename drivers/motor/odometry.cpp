#include "drivers/motor/odometry.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace omninav::motor {

Status WheelGeometry::Validate() const {
  if (!(wheel_radius_m > 0.0) || !std::isfinite(wheel_radius_m))
    return Status::Invalid("wheel_radius_m must be > 0");
  if (!(track_m > 0.0) || !std::isfinite(track_m)) return Status::Invalid("track_m must be > 0");
  if (counts_per_rev <= 0) return Status::Invalid("counts_per_rev must be > 0");
  if (!(max_wheel_speed_radps > 0.0)) return Status::Invalid("max_wheel_speed_radps must be > 0");
  if (!(slip_variance_m2_per_m >= 0.0))
    return Status::Invalid("slip_variance_m2_per_m must be >= 0");
  return Status::Ok();
}

double WheelGeometry::counts_to_rad(double counts) const {
  return counts * 2.0 * std::numbers::pi / counts_per_rev;
}

double WheelGeometry::radps_to_counts_per_s(double radps) const {
  return radps * counts_per_rev / (2.0 * std::numbers::pi);
}

void OdometryIntegrator::reset_pose() {
  const uint64_t updates = odo_.updates, rejected = odo_.rejected_jumps;
  odo_ = Odometry{};
  odo_.updates = updates;
  odo_.rejected_jumps = rejected;
  odo_.left_wheel_rad = 0.0;
  odo_.right_wheel_rad = 0.0;
}

void OdometryIntegrator::update(Timestamp stamp, int32_t left_counts, int32_t right_counts) {
  if (have_stamp_ && stamp <= last_stamp_) return;
  const double dt = have_stamp_ ? ToSeconds(stamp - last_stamp_) : 0.0;
  // Modulo-2^32 difference: correct across the i32 wrap-around.
  auto delta = [](int32_t now, int32_t before) {
    return static_cast<int32_t>(static_cast<uint32_t>(now) - static_cast<uint32_t>(before));
  };
  // The bound uses at least half a second: the stamps are the master's SYNC times, and a drive
  // that was stalled may have sampled later than its SYNC; only a restart-sized jump is refused.
  const double max_counts =
      g_.radps_to_counts_per_s(g_.max_wheel_speed_radps) * std::max(dt, 0.5) + 2.0;
  double d_left_rad = 0.0, d_right_rad = 0.0;
  bool moved = have_left_ && have_right_ && dt > 0.0;
  if (moved) {
    const int32_t dl = delta(left_counts, last_left_);
    const int32_t dr = delta(right_counts, last_right_);
    if (std::abs(static_cast<double>(dl)) > max_counts ||
        std::abs(static_cast<double>(dr)) > max_counts) {
      ++odo_.rejected_jumps;
      moved = false;
    } else {
      d_left_rad = g_.counts_to_rad(g_.invert_left ? -static_cast<double>(dl) : dl);
      d_right_rad = g_.counts_to_rad(g_.invert_right ? -static_cast<double>(dr) : dr);
    }
  }
  last_left_ = left_counts;
  last_right_ = right_counts;
  const bool was_based = have_left_ && have_right_;
  have_left_ = have_right_ = true;
  last_stamp_ = stamp;
  have_stamp_ = true;
  odo_.stamp = stamp;
  ++odo_.updates;
  if (!moved) {
    if (!was_based) return;  // first sample of a wheel: only the baseline
    odo_.v_mps = odo_.omega_radps = 0.0;
    odo_.left_wheel_radps = odo_.right_wheel_radps = 0.0;
    return;
  }

  const double dsl = d_left_rad * g_.wheel_radius_m;
  const double dsr = d_right_rad * g_.wheel_radius_m;
  const double ds = 0.5 * (dsr + dsl);
  const double dth = (dsr - dsl) / g_.track_m;
  const double phi = odo_.theta_rad + 0.5 * dth;
  const double c = std::cos(phi), s = std::sin(phi);

  // Covariance: P' = Fp P Fp^T + Fd Q Fd^T with Q = diag(k|dsr|, k|dsl|).
  const double fp[3][3] = {{1, 0, -ds * s}, {0, 1, ds * c}, {0, 0, 1}};
  const double b = g_.track_m;
  const double fd[3][2] = {{0.5 * c - ds / (2 * b) * s, 0.5 * c + ds / (2 * b) * s},
                           {0.5 * s + ds / (2 * b) * c, 0.5 * s - ds / (2 * b) * c},
                           {1.0 / b, -1.0 / b}};
  const double q[2] = {g_.slip_variance_m2_per_m * std::abs(dsr),
                       g_.slip_variance_m2_per_m * std::abs(dsl)};
  double p[3][3], fpp[3][3], out[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) p[i][j] = odo_.covariance[static_cast<size_t>(i * 3 + j)];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      fpp[i][j] = 0;
      for (int k = 0; k < 3; ++k) fpp[i][j] += fp[i][k] * p[k][j];
    }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      out[i][j] = 0;
      for (int k = 0; k < 3; ++k) out[i][j] += fpp[i][k] * fp[j][k];
      for (int k = 0; k < 2; ++k) out[i][j] += fd[i][k] * q[k] * fd[j][k];
    }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) odo_.covariance[static_cast<size_t>(i * 3 + j)] = out[i][j];

  odo_.x_m += ds * c;
  odo_.y_m += ds * s;
  odo_.theta_rad += dth;
  odo_.left_wheel_rad += d_left_rad;
  odo_.right_wheel_rad += d_right_rad;
  odo_.v_mps = ds / dt;
  odo_.omega_radps = dth / dt;
  odo_.left_wheel_radps = d_left_rad / dt;
  odo_.right_wheel_radps = d_right_rad / dt;
  odo_.valid = true;
}

}  // namespace omninav::motor
