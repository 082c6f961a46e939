#include "offset_diff_drive/drive/dynamic_limiter.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "offset_diff_drive/config/error.h"

namespace odd::drive {

void DynamicBounds::validate() const {
  auto in = [](double v, double lo, double hi, bool open_lo, const char* name) {
    if (!(open_lo ? v > lo : v >= lo) || !(v <= hi)) {
      std::ostringstream os;
      os << "drive: '" << name << "' must be in " << (open_lo ? "(" : "[") << lo << ", " << hi
         << "], got " << v;
      throw config::Error(os.str());
    }
  };
  in(torque_fraction, 0.0, 1.0, true, "dynamic_torque_fraction");
  in(traction_use, 0.0, 1.0, true, "dynamic_traction_use_max");
  in(margin, 0.0, 0.5, false, "dynamic_margin_min");
}

Vector3 motorTorqueLimits(const RobotParams& p) {
  return Vector3(p.wheel_torque_max, p.wheel_torque_max, p.platform_torque_max);
}

Vector3 DynamicBounds::torqueMax(const RobotParams& p) const {
  return torque_fraction * motorTorqueLimits(p);
}

double DynamicBounds::marginBound(const RobotParams& p, const Configuration& c) const {
  return std::min(margin, tipoverMargin(p, c) - 1e-9);
}

namespace {

// The inverse dynamics of one acceleration: torques, multipliers and the zero-moment point,
// each affine in the axis accelerations (so in the step's scale).
struct Prediction {
  Vector3 u;
  Vector5 lambda;
  Support support;
};

// The robot at c moving at qd, whose demand the limiter predicts for several accelerations.
struct State {
  State(const RobotParams& p, const Configuration& c, const Vector8& qd)
      : p(p), c(c), qd(qd), dynamics(p, c, qd, jointFriction(p, qd)) {}
  const RobotParams& p;
  const Configuration& c;
  Vector8 qd;
  InverseDynamicsAt dynamics;
};

Vector3 torques(const State& s, const Vector3& axis_accel) {
  return s.dynamics.solve(s.dynamics.acceleration(axis_accel)).u;
}

Prediction predict(const State& s, const Vector3& axis_accel) {
  const Vector8 qdd = s.dynamics.acceleration(axis_accel);
  const InverseSolution inv = s.dynamics.solve(qdd);
  return {inv.u, inv.lambda, dynamicSupport(s.p, s.c, s.qd, qdd)};
}

DynamicDemand demandOf(const RobotParams& p, const Configuration& c, const Prediction& x) {
  const ContactForces f = contactForces(p, c, x.lambda, x.support);
  DynamicDemand d;
  d.torque = x.u;
  d.normal = f.normal;
  d.traction_use = f.traction_use;
  d.traction_use_max = f.traction_use_max;
  d.margin = x.support.tipoverMargin();
  d.zmp = x.support.zmp;
  d.zmp_base = rotate(d.zmp - c.p(), -c.q[kThetaP]);
  return d;
}

// x0 + s (x1 - x0).
Prediction blend(const Prediction& x0, const Prediction& x1, double s) {
  Prediction x = x0;
  x.u += s * (x1.u - x0.u);
  x.lambda += s * (x1.lambda - x0.lambda);
  x.support.zmp += s * (x1.support.zmp - x0.support.zmp);
  return x;
}

// How long the direction-keeping ramp from `rates` to rest lasts at `decel` per axis: the
// slowest axis' time [s] (all axes reach zero together).
double rampTime(const Vector3& rates, const Vector3& decel) {
  return rates.cwiseAbs().cwiseQuotient(decel).maxCoeff();
}

// The largest s in [0, hi] with v0 + s (v1 - v0) <= bound, given v0 <= bound.
double upTo(double v0, double v1, double bound, double hi) {
  const double dv = v1 - v0;
  return dv > 0.0 ? std::min(hi, (bound - v0) / dv) : hi;
}

// brakingDeceleration along `rates` for the robot in state s.
Vector3 braking(const State& s, const Vector3& rates, const Vector3& accel_max,
                const DynamicBounds& b) {
  const double t = rampTime(rates, accel_max);  // at the axes' full deceleration
  if (t == 0.0) return accel_max;
  const Vector3 hold = torques(s, Vector3::Zero());
  const Vector3 full = torques(s, -rates / t);
  // The torques are affine in the share x of that deceleration: the largest x within the bound
  // (at least 5 %: a motor already beyond its bound at constant speed still brakes).
  const Vector3 torque_max = b.torqueMax(s.p);
  double x = 1.0;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(hold[i]) < torque_max[i]) {
      x = std::min({x, upTo(hold[i], full[i], torque_max[i], 1.0),
                    upTo(-hold[i], -full[i], torque_max[i], 1.0)});
    }
  }
  return std::max(x, 0.05) * accel_max;
}

}  // namespace

DynamicDemand predictDemand(const RobotParams& p, const Configuration& c, const Vector3& nu,
                            const Vector3& axis_accel) {
  if (!c.q.allFinite() || !nu.allFinite() || !axis_accel.allFinite()) {
    throw std::invalid_argument("predictDemand: non-finite input");
  }
  return demandOf(p, c, predict(State(p, c, ratesFromAxes(p, c, nu)), axis_accel));
}

double stoppingMargin(const RobotParams& p, const Configuration& c, const Vector3& rates,
                      const Vector3& braking, double dt) {
  // The rates hold for the period; then the direction-keeping ramp lasts the slowest axis' time,
  // over which the coordinates move by their rates times half of it. (Without the period, a
  // creep slow enough to stop at once would never be seen to lessen the margin.)
  const double t = rampTime(rates, braking);
  if (t == 0.0) return tipoverMargin(p, c);
  Configuration at_rest = c;
  at_rest.q += (dt + 0.5 * t) * ratesFromAxes(p, c, rates);
  return tipoverMargin(p, at_rest);
}

Vector3 brakingDeceleration(const RobotParams& p, const Configuration& c, const Vector3& nu,
                            const Vector3& along, const Vector3& accel_max,
                            const DynamicBounds& b) {
  if (!c.q.allFinite() || !nu.allFinite() || !along.allFinite()) {
    throw std::invalid_argument("brakingDeceleration: non-finite input");
  }
  return braking(State(p, c, ratesFromAxes(p, c, nu)), along, accel_max, b);
}

DynamicLimited limitDynamics(const RobotParams& p, const Configuration& c, const Vector3& previous,
                             const Vector3& limited, const Vector3& accel_max, double dt,
                             const DynamicBounds& b) {
  if (!c.q.allFinite() || !previous.allFinite() || !limited.allFinite() ||
      !accel_max.allFinite() || !(accel_max.minCoeff() > 0.0) || !(dt > 0.0) ||
      !std::isfinite(dt)) {
    throw std::invalid_argument("limitDynamics: non-finite input, accel_max <= 0 or dt <= 0");
  }
  const Vector3 torque_max = b.torqueMax(p);
  // The margin bound needs the static margin only below `margin`: computed once, when needed.
  double margin = b.margin;
  bool margin_known = false;
  auto marginBound = [&] {
    if (!margin_known) {
      margin = b.marginBound(p, c);
      margin_known = true;
    }
    return margin;
  };
  // Which bound a demand crosses (kNone: none).
  auto crossed = [&](const DynamicDemand& d) {
    if ((d.torque.cwiseAbs() - torque_max).maxCoeff() > 0.0) return Bound::kTorque;
    if (d.margin < b.margin && d.margin < marginBound()) return Bound::kTipover;
    // A lifted wheel (normal load <= 0: infinite traction use) has no friction to keep; the
    // margin, by its bound, says whether the robot may be there.
    if (std::isfinite(d.traction_use_max) && d.traction_use_max > b.traction_use) {
      return Bound::kTraction;
    }
    return Bound::kNone;
  };

  // Every prediction is made at the rates the period starts from: one factorisation of the
  // dynamics serves them all.
  const State now(p, c, ratesFromAxes(p, c, previous));
  // A platform turning a payload towards an edge, or a turn into one, is stopped before the
  // margin would be crossed, not after.
  // How fast it can brake: the axes' deceleration, as far as the motors' torque bound allows
  // it (a heavy payload on the platform brakes at a fraction of platform_accel_max).
  const Vector3 decel = braking(now, limited.isZero() ? previous : limited, accel_max, b);
  auto stopMargin = [&](const Vector3& rates) { return stoppingMargin(p, c, rates, decel, dt); };

  const Prediction step = predict(now, (limited - previous) / dt);
  DynamicLimited out;
  out.rates = limited;
  out.demand = demandOf(p, c, step);
  out.stop_margin = stopMargin(limited);
  if (!b.enabled) return out;  // the prediction only
  if (crossed(out.demand) == Bound::kNone &&
      !(out.stop_margin < b.margin && out.stop_margin < marginBound())) {
    return out;  // the identity: nothing acts
  }
  out.limited = true;
  const Prediction hold = predict(now, Vector3::Zero());
  const DynamicDemand at_hold = demandOf(p, c, hold);
  Bound hold_crossed = crossed(at_hold);
  if (hold_crossed == Bound::kNone && stopMargin(previous) < marginBound()) {
    hold_crossed = Bound::kTipover;  // even braking now ends beyond the margin: brake now
  }
  if (hold_crossed != Bound::kNone) {
    // The speed is the cause: down along the rates' own direction at the deceleration the
    // motors' torque bound allows (brakingDeceleration: accel_max where they can; a command
    // faster than the motors can follow would leave the robot turning on past it, and predict
    // torques it cannot have). The braking is not limited in turn: it adds its own inertial
    // forces, but holding on keeps the robot where the bound is crossed (in the uncompensated
    // reversal, braking as gently as crosses the bounds least left the odometry 0.93 m off the
    // truth, braking at the axes' deceleration 0.25 m; docs/model.md#the-dynamic-limiter).
    out.slowing = true;
    out.acting = hold_crossed;
    const Vector3 slow = limited.isZero() ? decel : braking(now, previous, accel_max, b);
    const double t = rampTime(previous, slow);  // > 0: holding crossed a bound
    out.rates = (1.0 - std::min(1.0, dt / t)) * previous;
    out.scale = 0.0;  // the step is replaced
    out.demand = demandOf(p, c, predict(now, (out.rates - previous) / dt));
    out.stop_margin = stopMargin(out.rates);
    return out;
  }
  // The torques and the edges' distances are affine in the scale s of the step: their bounds
  // give s in closed form. Traction use is not (the normal loads move with s, and the axle's
  // lateral force is shared in their proportion): bisection from holding, which keeps it, finds
  // a scale that keeps it too (the largest where it is quasi-convex in s, as the caster's is).
  double hi = 1.0;
  Bound acting = Bound::kNone;
  auto narrow = [&](double s, Bound bound) {
    if (s < hi) {
      hi = std::max(0.0, s);
      acting = bound;
    }
  };
  for (int i = 0; i < 3; ++i) {
    const double u0 = hold.u[i], u1 = step.u[i];
    narrow(std::min(upTo(u0, u1, torque_max[i], 1.0), upTo(-u0, -u1, torque_max[i], 1.0)),
           Bound::kTorque);
  }
  const std::array<double, 3> e0 = hold.support.edgeDistances(), e1 = step.support.edgeDistances();
  for (int k = 0; k < 3; ++k) narrow(upTo(-e0[k], -e1[k], -marginBound(), 1.0), Bound::kTipover);
  Prediction best = blend(hold, step, hi);
  auto slides = [&](const Prediction& x) {
    const double use = demandOf(p, c, x).traction_use_max;
    return std::isfinite(use) && use > b.traction_use;
  };
  if (slides(best)) {
    double lo = 0.0;  // keeps the bound (hold does)
    while (hi - lo > 1e-6) {
      const double mid = 0.5 * (lo + hi);
      (slides(blend(hold, step, mid)) ? hi : lo) = mid;
    }
    hi = lo;
    acting = Bound::kTraction;
    best = blend(hold, step, hi);
  }
  // The margin at rest after braking: by bisection too (holding keeps it, as checked above).
  auto rates = [&](double s) { return (previous + s * (limited - previous)).eval(); };
  if (stopMargin(rates(hi)) < marginBound()) {
    double lo = 0.0;
    while (hi - lo > 1e-6) {
      const double mid = 0.5 * (lo + hi);
      (stopMargin(rates(mid)) < marginBound() ? hi : lo) = mid;
    }
    hi = lo;
    acting = Bound::kTipover;
    best = blend(hold, step, hi);
  }
  out.scale = hi;
  out.acting = acting;
  out.rates = rates(hi);
  out.demand = demandOf(p, c, best);
  out.stop_margin = stopMargin(out.rates);
  return out;
}

RateFilter runnerFilter(const RobotParams& p, const DynamicBounds& b, const Vector3& accel_max) {
  b.validate();
  DynamicBounds on = b;
  on.enabled = true;
  return [p, on, accel_max](const Configuration& c, const Vector3& previous, const Vector3& next,
                            double dt) {
    const DynamicLimited d = limitDynamics(p, c, previous, next, accel_max, dt, on);
    return FilteredRates{d.rates, d.limited};
  };
}

}  // namespace odd::drive
