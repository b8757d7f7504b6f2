// The CiA 402 master's outputs as the state machine's inputs, and a body twist as wheel speeds:
// one mapping shared by every MotionBackend (simulated drives and the SocketCAN drive thread), so
// that simulation and robot judge "operational" and "fault" the same way.
//
// Thread-safety: pure functions.
#pragma once

#include "drivers/motor/diff_drive_master.h"
#include "nav/statemachine/inputs.h"

namespace omninav {

sm::OdometryInput ToOdometryInput(const motor::Odometry& o);
// valid: the master is running; fault: a drive fault, bus-off or a lost drive; operational: no
// reason other than the deadman holds the wheels.
sm::MotorInput ToMotorInput(const motor::MotorState& s);

struct WheelSpeeds {
  double left_radps = 0, right_radps = 0;  // forward positive for both wheels
};
WheelSpeeds TwistToWheels(const motor::WheelGeometry& g, double v_mps, double w_radps);

}  // namespace omninav
