#include "daemon/runtime/drive_inputs.h"

namespace omninav {

sm::OdometryInput ToOdometryInput(const motor::Odometry& o) {
  sm::OdometryInput in;
  in.valid = o.valid;
  in.pose.x_m = o.x_m;
  in.pose.y_m = o.y_m;
  in.pose.theta_rad = o.theta_rad;
  in.v_mps = o.v_mps;
  in.w_radps = o.omega_radps;
  in.stamp = o.stamp;
  return in;
}

sm::MotorInput ToMotorInput(const motor::MotorState& s) {
  sm::MotorInput in;
  in.valid = s.phase == motor::MasterPhase::kRunning;
  const uint32_t fault_bits =
      motor::stop::kDriveFault | motor::stop::kBusOff | motor::stop::kDriveLost;
  in.fault = (s.stop_reasons & fault_bits) != 0;
  in.operational = (s.stop_reasons & (motor::stop::kDriveNotReady | motor::stop::kNotEnabled |
                                      motor::stop::kNotRunning | fault_bits)) == 0;
  in.fault_code =
      s.drives[0].last_emcy_code ? s.drives[0].last_emcy_code : s.drives[1].last_emcy_code;
  in.stamp = s.stamp;
  return in;
}

WheelSpeeds TwistToWheels(const motor::WheelGeometry& g, double v_mps, double w_radps) {
  WheelSpeeds s;
  s.left_radps = (v_mps - w_radps * g.track_m / 2) / g.wheel_radius_m;
  s.right_radps = (v_mps + w_radps * g.track_m / 2) / g.wheel_radius_m;
  return s;
}

}  // namespace omninav
