#include "offset_diff_drive/drive/drive_core.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace odd::drive {

void DriveSettings::validate(const RobotParams& p) const {
  mux.validate();
  compensation.validate();
  odometry.validate();
  auto within = [](double v, double hi, const char* name) {
    if (!(v > 0.0 && v <= hi)) {
      std::ostringstream os;
      os << "drive: '" << name << "' must be in (0, " << hi << "] (the parameter set's), got "
         << v;
      throw ConfigError(os.str());
    }
  };
  within(wheel_speed_max, p.wheel_speed_max, "wheel_speed_max");
  within(platform_speed_max, p.platform_speed_max, "platform_speed_max");
  for (int i = 0; i < 3; ++i) {
    requirePositive(accel_max[i], "drive", i < 2 ? "wheel_accel_max" : "platform_accel_max");
  }
  if (!(period > 0.0 && period <= 0.1)) {
    throw ConfigError("drive: 'period' must be in (0, 0.1] s, got " + std::to_string(period));
  }
}

DriveSettings DriveSettings::defaults(const RobotParams& p) {
  DriveSettings s;
  s.wheel_speed_max = p.wheel_speed_max;
  s.platform_speed_max = p.platform_speed_max;
  s.compensation.enabled = true;
  CompensationBand band;
  band.offset_min = -deg2rad(25.0);
  band.offset_max = deg2rad(25.0);
  s.compensation.region = CompensationRegion({band});
  s.odometry.spike_rate = Vector3(3 * p.wheel_speed_max, 3 * p.wheel_speed_max,
                                  3 * p.platform_speed_max);
  return s;
}

DriveCore::DriveCore(const RobotParams& p, const DriveSettings& s)
    : p_(p), s_(s), mux_(s.mux), odometry_(p, s.odometry) {
  p_.validate();
  s_.validate(p_);
  limited_ = p_;
  limited_.wheel_speed_max = s_.wheel_speed_max;
  limited_.platform_speed_max = s_.platform_speed_max;
}

void DriveCore::reconfigure(const DriveSettings& s) {
  s.validate(p_);
  s_ = s;
  mux_.setSettings(s.mux);
  limited_.wheel_speed_max = s_.wheel_speed_max;
  limited_.platform_speed_max = s_.platform_speed_max;
}

DriveStep DriveCore::step(double t) {
  DriveStep d;
  d.t = t;
  const double dt = stepped_ ? std::clamp(t - last_.t, 1e-4, 10 * s_.period) : s_.period;
  const double theta_c = odometry_.thetaC();
  const CommandMux::Selected sel = mux_.select(t, odometry_.thetaP());
  d.source = sel.source;
  d.input = sel.command;
  d.cmd_vel_timed_out = sel.cmd_vel_timed_out;
  d.setpoint_timed_out = sel.setpoint_timed_out;
  d.comp = compensate(s_.compensation, p_.d1, theta_c, d.input.v, d.input.omega);  // eq. 25
  const LimitedTwist lim =
      limitTwist(limited_, theta_c, Vector3(d.comp.v.x(), d.comp.v.y(), d.input.wp));
  d.speed_scale = lim.scale;
  const Vector3 desired = enabled_ ? lim.axis_rates : Vector3::Zero();
  d.accel = limitAxisAcceleration(desired, last_.axis_rates, s_.accel_max, dt);
  d.axis_rates = d.accel.rates;
  if (!d.axis_rates.allFinite()) throw std::runtime_error("drive: non-finite axis rates");
  d.twist_out = jacobian(p_, theta_c) * d.axis_rates;
  d.enable = enabled_;
  d.reset = reset_pending_;
  reset_pending_ = false;
  last_ = d;
  stepped_ = true;
  return d;
}

}  // namespace odd::drive
