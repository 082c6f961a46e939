#include "offset_diff_drive/drive/drive_controller.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace odd::drive {

void BodyLimits::validate() const {
  for (const auto& [v, name] : {std::pair<double, const char*>{forward_speed, "forward_speed"},
                                {backward_speed, "backward_speed"},
                                {lateral_speed, "lateral_speed"},
                                {turn_rate, "turn_rate"},
                                {accel, "accel"},
                                {angular_accel, "angular_accel"},
                                {jerk, "jerk"},
                                {angular_jerk, "angular_jerk"}}) {
    if (!(v > 0.0)) {
      throw config::Error(std::string("drive: body limit '") + name + "' must be > 0, got " +
                          std::to_string(v));
    }
  }
}

double bodySpeedFactor(const BodyLimits& b, const Vector3& t) {
  double f = 1.0;
  const auto cap = [&f](double value, double limit) {
    if (value > limit) f = std::min(f, limit / value);
  };
  cap(t.x(), b.forward_speed);
  cap(-t.x(), b.backward_speed);
  cap(std::abs(t.y()), b.lateral_speed);
  cap(std::abs(t.z()), b.turn_rate);
  return f;
}

void DriveSettings::validate(const RobotParams& p) const {
  mux.validate();
  compensation.validate();
  odometry.validate();
  dynamics.validate();
  if (!(lookahead >= 0.0 && lookahead <= 1.0)) {
    throw config::Error("drive: 'dynamic_lookahead' must be in [0, 1] s, got " +
                        std::to_string(lookahead));
  }
  auto within = [](double v, double hi, const char* name) {
    if (!(v > 0.0 && v <= hi)) {
      std::ostringstream os;
      os << "drive: '" << name << "' must be in (0, " << hi << "] (the parameter set's), got "
         << v;
      throw config::Error(os.str());
    }
  };
  within(wheel_speed_max, p.wheel_speed_max, "wheel_speed_max");
  within(platform_speed_max, p.platform_speed_max, "platform_speed_max");
  for (int i = 0; i < 3; ++i) {
    requirePositive(accel_max[i], "drive", i < 2 ? "wheel_accel_max" : "platform_accel_max");
    if (!(jerk_max[i] > 0.0)) {
      throw config::Error(std::string("drive: '") +
                          (i < 2 ? "wheel_jerk_max" : "platform_jerk_max") + "' must be > 0");
    }
  }
  body.validate();
  if (!(period > 0.0 && period <= 0.1)) {
    throw config::Error("drive: 'period' must be in (0, 0.1] s, got " + std::to_string(period));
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
  s.compensation.hysteresis = deg2rad(10.0);
  s.odometry.spike_rate = 3.0 * speedLimits(p);
  return s;
}

DriveController::DriveController(const RobotParams& p, const DriveSettings& s)
    : p_(p), s_(s), mux_(s.mux), odometry_(p, s.odometry) {
  p_.validate();
  s_.validate(p_);
  setParams(p_);
}

void DriveController::setParams(const RobotParams& p) {
  p_ = p;
  limited_ = p;
  limited_.wheel_speed_max = s_.wheel_speed_max;
  limited_.platform_speed_max = s_.platform_speed_max;
}

void DriveController::setPayload(double mass, double x, double y, double height) {
  const RobotParams p = p_.withPayload(mass, x, y, height);
  // Where the robot stands it must not tip with it: a wheel already lifted has no traction to
  // limit, and no command could be judged against it.
  const double margin = tipoverMargin(p, odometry_.configuration());
  if (!(margin > 0.0)) {
    std::ostringstream os;
    os << "drive: a payload of " << mass << " kg at (" << x << ", " << y
       << ") m tips the robot where it stands (static tip-over margin " << margin << " m)";
    throw config::Error(os.str());
  }
  setParams(p);
}

void DriveController::setDriveFeedback(const Vector3& torque) {
  if (torque.allFinite() && !torque.isZero()) {
    feedback_ = DriveFeedback{torque};
  } else {
    feedback_.reset();
  }
}

void DriveController::reconfigure(const DriveSettings& s) {
  s.validate(p_);
  s_ = s;
  mux_.setSettings(s.mux);
  setParams(p_);
}

DriveStep DriveController::step(double t) {
  DriveStep d;
  d.t = t;
  const double dt = stepped_ ? std::clamp(t - last_.t, 1e-4, 10 * s_.period) : s_.period;
  odometry_.integrateCommand(t, last_.axis_rates);  // open loop: the command the PLC held
  const double theta_c = odometry_.thetaC(), theta_p = odometry_.thetaP();
  const CommandMux::Selected sel = mux_.select(t, theta_p);
  d.source = sel.source;
  d.input = sel.command;
  d.cmd_vel_timed_out = sel.cmd_vel_timed_out;
  d.setpoint_timed_out = sel.setpoint_timed_out;
  d.comp = compensate(s_.compensation, p_.d1, theta_c, d.input.v, d.input.omega,  // eq. 25
                      stepped_ && last_.comp.applied());
  // The speed limits by one factor, the body's and the axes': the most restrictive wins.
  const Vector3 twist(d.comp.v.x(), d.comp.v.y(), d.input.wp);  // odom
  const Vec2 v_base = rotate(d.comp.v, -theta_p);
  const double body = bodySpeedFactor(s_.body, Vector3(v_base.x(), v_base.y(), d.input.wp));
  const LimitedTwist lim = limitTwist(limited_, theta_c, body * twist);
  d.speed_scale = body * lim.scale;
  if (lim.scale < 1.0) {
    d.acting = Bound::kAxisSpeed;
  } else if (body < 1.0) {
    d.acting = Bound::kBodySpeed;
  }
  const Vector3 desired = enabled_ ? lim.axis_rates : Vector3::Zero();
  // The accelerations and jerks, of the axes and of the body twist, by one factor too.
  RateLimits rates = axisLimits(s_.accel_max, s_.jerk_max);
  const BodyLimits& b = s_.body;
  if (std::isfinite(b.accel) || std::isfinite(b.angular_accel) || std::isfinite(b.jerk) ||
      std::isfinite(b.angular_jerk)) {
    const Matrix3 J = jacobian(p_, theta_c);  // (vx, vy) in odom and theta_p_dot per axis rate
    const double c = std::cos(theta_p), s = std::sin(theta_p);
    const Vector3 rows[3] = {c * J.row(0).transpose() + s * J.row(1).transpose(),
                             -s * J.row(0).transpose() + c * J.row(1).transpose(),
                             J.row(2).transpose()};
    for (int i = 0; i < 3; ++i) {
      RateRow r;
      r.c = rows[i];
      r.accel = i < 2 ? b.accel : b.angular_accel;
      r.jerk = i < 2 ? b.jerk : b.angular_jerk;
      r.accel_bound = Bound::kBodyAccel;
      r.jerk_bound = Bound::kBodyJerk;
      rates.add(r);
    }
  }
  d.accel = limitRates(desired, last_.axis_rates, accel_, rates, dt);
  if (d.accel.limited) d.acting = d.accel.acting;  // what bound the command this period
  d.axis_rates = d.accel.rates;
  // What the step asks of the motors, friction and the support, at the odometry's estimate of
  // the configuration; the dynamic limiter scales it back where it would cross a bound.
  const Configuration& q = odometry_.configuration();
  // (Off, the same prediction for chassis_state, without limiting.)
  // Where the kinematic limits held the axes back, their rates cannot follow the command's turn
  // and change slowly: holding them is where the robot goes next, and the limiter looks there.
  const double lookahead = d.accel.limited ? s_.lookahead : 0.0;
  d.dynamics = limitDynamics(p_, q, last_.axis_rates, d.axis_rates, s_.accel_max, dt, s_.dynamics,
                             lookahead, s_.loop_response && feedback_ ? &*feedback_ : nullptr);
  if (d.dynamics.limited) {
    d.acting = d.dynamics.acting;
    const double n2 = d.axis_rates.squaredNorm();
    d.dynamic_factor = n2 > 0.0 ? d.dynamics.rates.dot(d.axis_rates) / n2 : 1.0;
    d.axis_rates = d.dynamics.rates;
  }
  if (!d.axis_rates.allFinite()) throw std::runtime_error("drive: non-finite axis rates");
  // The stages after limitTwist step from the last rates towards the limited ones: within the
  // limits but for their rounding. What goes to the PLC is within them exactly.
  d.axis_rates = onSpeedLimits(limited_, d.axis_rates);
  d.twist_out = jacobian(p_, theta_c) * d.axis_rates;
  d.enable = enabled_;
  d.reset = reset_pending_;
  reset_pending_ = false;
  accel_ = (d.axis_rates - last_.axis_rates) / dt;
  last_ = d;
  stepped_ = true;
  return d;
}

}  // namespace odd::drive
