#include "offset_diff_drive/drive/command_mux.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "offset_diff_drive/params.h"

namespace odd::drive {

const char* toString(Source s) {
  switch (s) {
    case Source::kNone:
      return "none";
    case Source::kCmdVel:
      return "cmd_vel";
    case Source::kSetpoint:
      return "setpoint";
  }
  return "unknown";
}

void MuxSettings::validate() const {
  requireNonNegative(cmd_vel_timeout, "drive", "cmd_vel_timeout");
  requireNonNegative(setpoint_timeout, "drive", "setpoint_timeout");
  requireNonNegative(omega_filter, "drive", "omega_filter");
  requirePositive(omega_step, "drive", "omega_step");
  requirePositive(min_speed, "drive", "min_speed");
}

CommandMux::CommandMux(const MuxSettings& s) : s_(s) {
  s_.validate();
}

void CommandMux::setSettings(const MuxSettings& s) {
  s.validate();
  s_ = s;
}

void CommandMux::setCmdVel(double t, const Vector3& twist) {
  if (!twist.allFinite() || !std::isfinite(t)) {
    throw std::invalid_argument("cmd_vel: non-finite value");
  }
  const double speed = twist.head<2>().norm();
  if (speed < s_.min_speed) {
    have_direction_ = false;  // no direction: its rate is not defined, and decays away
    direction_rate_ = 0.0;
  } else {
    const double direction = std::atan2(twist.y(), twist.x());
    const double dt = t - cmd_vel_t_;
    if (have_direction_ && have_cmd_vel_ && dt > 0.0) {
      const double change = wrapAngle(direction - direction_);
      if (std::abs(change) > s_.omega_step) {
        direction_rate_ = 0.0;  // a step: no path turns like that
      } else {
        // First-order low-pass, exact for the interval between the messages.
        const double a = s_.omega_filter > 0.0 ? 1.0 - std::exp(-dt / s_.omega_filter) : 1.0;
        direction_rate_ += a * (change / dt - direction_rate_);
      }
    }
    direction_ = direction;
    have_direction_ = true;
  }
  cmd_vel_ = twist;
  cmd_vel_t_ = t;
  have_cmd_vel_ = true;
}

void CommandMux::setSetpoint(double t, const TaskCommand& sp, bool in_odom) {
  if (!sp.v.allFinite() || !std::isfinite(sp.wp) || !std::isfinite(sp.omega) ||
      !std::isfinite(t)) {
    throw std::invalid_argument("setpoint: non-finite value");
  }
  setpoint_ = sp;
  setpoint_in_odom_ = in_odom;
  setpoint_t_ = t;
  have_setpoint_ = true;
}

bool CommandMux::fresh(double t, double stamp, double timeout) const {
  return timeout == 0.0 || t - stamp <= timeout;
}

CommandMux::Selected CommandMux::select(double t, double theta_p) const {
  Selected out;
  const bool cmd_fresh = have_cmd_vel_ && fresh(t, cmd_vel_t_, s_.cmd_vel_timeout);
  const bool sp_fresh = have_setpoint_ && fresh(t, setpoint_t_, s_.setpoint_timeout);
  out.cmd_vel_timed_out = have_cmd_vel_ && !cmd_fresh;
  out.setpoint_timed_out = have_setpoint_ && !sp_fresh;
  if (cmd_fresh) {
    out.source = Source::kCmdVel;
    out.command.v = rotate(cmd_vel_.head<2>(), theta_p);
    out.command.wp = cmd_vel_.z();
    out.command.omega = cmd_vel_.z() + direction_rate_;
  } else if (sp_fresh) {
    out.source = Source::kSetpoint;
    out.command = setpoint_;
    if (!setpoint_in_odom_) out.command.v = rotate(setpoint_.v, theta_p);
  }
  return out;
}

}  // namespace odd::drive
