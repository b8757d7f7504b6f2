// MotionBackend: what the control thread needs from the drives, whichever they are.
//
// Each control cycle: Advance(t) (simulation: step the simulated world up to t; real: nothing),
// read odometry() and motor(), then Command(v, w, t). The wheel command is converted to wheel
// speeds here and handed to the CiA 402 master, whose deadman zeroes it if it goes stale.
//
// Thread-safety: every method on the control thread only.
#pragma once

#include "drivers/base/time.h"
#include "nav/statemachine/inputs.h"

namespace omninav {

struct TruthSample {  // simulation only: the plant's true pose, for status and benchmarks
  bool valid = false;
  double x_m = 0, y_m = 0, theta_rad = 0;
  int collisions = 0;
};

class MotionBackend {
 public:
  virtual ~MotionBackend() = default;
  // Simulation: advances the SimClock (and the CAN lockstep, drives, plant) to `t`.
  virtual void Advance(Timestamp t) = 0;
  virtual sm::OdometryInput odometry() const = 0;
  virtual sm::MotorInput motor() const = 0;
  // Body twist; converted to wheel speeds with the configured geometry.
  virtual void Command(double v_mps, double w_radps, Timestamp now) = 0;
  // The stereo pan head's target (rad, positive = left); called before Command() each cycle.
  // Backends without a head ignore it.
  virtual void CommandPan(double pan_rad, Timestamp now) {
    (void)pan_rad;
    (void)now;
  }
  // Quick stop and disable; called once when the loop ends.
  virtual void Shutdown(Timestamp now) = 0;
  virtual TruthSample truth() const { return {}; }
};

}  // namespace omninav
