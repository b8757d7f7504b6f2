#include "drivers/motor/pan_head.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "drivers/motor/diff_drive_master.h"

namespace omninav::motor {
namespace {
constexpr double kTwoPi = 2.0 * M_PI;
}  // namespace

Status PanHeadOptions::Validate() const {
  if (!present()) return Status::Ok();
  if (node_id > 127) return Status::Invalid("head node id must be 1..127 (0 = no head)");
  if (counts_per_rev <= 0) return Status::Invalid("head counts_per_rev must be > 0");
  if (!(min_pan_rad < max_pan_rad) || !(min_pan_rad > -M_PI) || !(max_pan_rad < M_PI))
    return Status::Invalid("head pan limits must satisfy -pi < min_pan_rad < max_pan_rad < pi");
  if (!(max_speed_radps > 0) || !(accel_radps2 > 0) || !(decel_radps2 > 0) ||
      !(quick_stop_decel_radps2 > 0))
    return Status::Invalid("head speeds and accelerations must be > 0");
  if (!(target_window_rad > 0) || !(retarget_threshold_rad >= 0))
    return Status::Invalid("head target_window_rad must be > 0, retarget_threshold_rad >= 0");
  if (command_timeout <= Duration{0} || feedback_timeout <= Duration{0} ||
      setpoint_ack_timeout <= Duration{0})
    return Status::Invalid("head timeouts must be > 0");
  return Status::Ok();
}

int32_t PanHeadOptions::rad_to_counts(double rad) const {
  const double c = std::round((inverted ? -rad : rad) * counts_per_rev / kTwoPi);
  return static_cast<int32_t>(std::clamp(c, -2147483648.0, 2147483647.0));
}

double PanHeadOptions::counts_to_rad(double counts) const {
  return (inverted ? -counts : counts) * kTwoPi / counts_per_rev;
}

uint32_t PanHeadOptions::rate_to_counts(double radps) const {
  const double c = std::round(std::abs(radps) * counts_per_rev / kTwoPi);
  return c > 4294967295.0 ? UINT32_MAX : static_cast<uint32_t>(c);
}

std::vector<SdoTransfer> PanHeadAxis::ModeObjects() const {
  const int32_t a = o_.rad_to_counts(o_.min_pan_rad), b = o_.rad_to_counts(o_.max_pan_rad);
  std::vector<SdoTransfer> v;
  v.push_back(SdoWrite(od::kModesOfOperation, 0, static_cast<uint8_t>(kModeProfilePosition), 1));
  v.push_back(SdoWrite(od::kProfileVelocity, 0, o_.rate_to_counts(o_.max_speed_radps), 4));
  v.push_back(SdoWrite(od::kProfileAcceleration, 0, o_.rate_to_counts(o_.accel_radps2), 4));
  v.push_back(SdoWrite(od::kProfileDeceleration, 0, o_.rate_to_counts(o_.decel_radps2), 4));
  v.push_back(
      SdoWrite(od::kQuickStopDeceleration, 0, o_.rate_to_counts(o_.quick_stop_decel_radps2), 4));
  v.push_back(SdoWrite(od::kQuickStopOptionCode, 0, 2, 2));
  v.push_back(SdoWrite(od::kSoftwarePositionLimit, 1, static_cast<uint32_t>(std::min(a, b)), 4));
  v.push_back(SdoWrite(od::kSoftwarePositionLimit, 2, static_cast<uint32_t>(std::max(a, b)), 4));
  v.push_back(
      SdoWrite(od::kPositionWindow, 0, std::max(1u, o_.rate_to_counts(o_.target_window_rad)), 4));
  return v;
}

bool PanHeadAxis::command(double pan_rad, Timestamp now) {
  if (!std::isfinite(pan_rad)) {
    ++bad_;
    return false;
  }
  const double c = std::clamp(pan_rad, o_.min_pan_rad, o_.max_pan_rad);
  if (c != pan_rad) ++clamped_;
  command_rad_ = c;
  command_time_ = now;
  have_command_ = true;
  return true;
}

void PanHeadAxis::on_feedback(int32_t position, int32_t velocity, Timestamp sync_time) {
  position_ = position;
  velocity_ = velocity;
  feedback_time_ = sync_time;
  have_feedback_ = true;
  ++feedback_frames_;
}

void PanHeadAxis::reset_handshake() {
  hs_ = Handshake::kIdle;
  held_ = false;
}

uint32_t PanHeadAxis::own_stop_reasons(Timestamp now) const {
  uint32_t r = 0;
  if (!have_command_ || now - command_time_ > o_.command_timeout) r |= stop::kDeadman;
  if (!have_feedback_ || now - feedback_time_ > o_.feedback_timeout) r |= stop::kOdometryLoss;
  return r;
}

uint16_t PanHeadAxis::setpoint_bits(Timestamp now, bool allowed, int32_t* target) {
  const bool ack = (statusword_ & sw::kSetpointAcknowledge) != 0;
  halted_ = !allowed;
  uint16_t bits = cw::kChangeSetImmediately | (allowed ? 0 : cw::kHalt);
  switch (hs_) {
    case Handshake::kWaitAck:
      if (ack) {
        held_target_ = hs_target_;
        held_ = true;
        ++acked_;
        hs_ = Handshake::kWaitAckClear;
      } else if (!allowed || now - hs_since_ > o_.setpoint_ack_timeout) {
        if (allowed) ++timeouts_;
        hs_ = Handshake::kWaitAckClear;  // withdraw: bit 4 down, then try again
      } else {
        bits |= cw::kNewSetpoint;  // hold bit 4 until the drive acknowledges
      }
      break;
    case Handshake::kWaitAckClear:
      if (!ack) hs_ = Handshake::kIdle;
      break;
    case Handshake::kIdle:
      break;
  }
  if (hs_ == Handshake::kIdle && allowed && !ack) {
    const int32_t want = o_.rad_to_counts(command_rad_);
    const double threshold =
        std::max(1.0, std::abs(static_cast<double>(o_.rad_to_counts(o_.retarget_threshold_rad))));
    const double moved = std::abs(static_cast<double>(want) - held_target_);
    if (!held_ || moved >= threshold) {
      hs_target_ = want;
      hs_since_ = now;
      hs_ = Handshake::kWaitAck;
      ++sent_;
      bits |= cw::kNewSetpoint;
    }
  }
  *target = hs_target_;
  return bits;
}

void PanHeadAxis::fill(PanHeadState* s, Timestamp now) const {
  s->present = o_.present();
  s->position_valid = have_feedback_ && now - feedback_time_ <= o_.feedback_timeout;
  s->position_rad = o_.counts_to_rad(position_);
  s->velocity_radps = o_.counts_to_rad(velocity_);
  s->position_stamp = feedback_time_;
  s->commanded_rad = command_rad_;
  s->setpoint_rad = o_.counts_to_rad(held_target_);
  s->setpoint_held = held_;
  s->target_reached = (statusword_ & sw::kTargetReached) != 0;
  s->at_limit = (statusword_ & sw::kInternalLimit) != 0;
  s->halted = halted_;
  s->setpoints_sent = sent_;
  s->setpoints_acknowledged = acked_;
  s->setpoint_timeouts = timeouts_;
  s->commands_clamped = clamped_;
  s->bad_commands = bad_;
  s->feedback_frames = feedback_frames_;
}

}  // namespace omninav::motor
