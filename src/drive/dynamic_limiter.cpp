#include "offset_diff_drive/drive/dynamic_limiter.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "offset_diff_drive/small_lu.h"

namespace odd::drive {

namespace {

using Prediction = DemandAt::Prediction;

Bound toBound(DemandBound b) {
  switch (b) {
    case DemandBound::kTorque:
      return Bound::kTorque;
    case DemandBound::kTraction:
      return Bound::kTraction;
    case DemandBound::kTipover:
      return Bound::kTipover;
    case DemandBound::kNone:
      break;
  }
  return Bound::kNone;
}

// How long the direction-keeping ramp from `rates` to rest lasts at `decel` per axis: the
// slowest axis' time [s] (all axes reach zero together).
double rampTime(const Vector3& rates, const Vector3& decel) {
  return rates.cwiseAbs().cwiseQuotient(decel).maxCoeff();
}

// brakingDeceleration along `rates` for the robot in state s.
Vector3 braking(const RobotParams& p, const DemandAt& s, const Vector3& rates,
                const Vector3& accel_max, const DynamicBounds& b) {
  const double t = rampTime(rates, accel_max);  // at the axes' full deceleration
  if (t == 0.0) return accel_max;
  const Vector3 hold = s.torques(Vector3::Zero());
  const Vector3 full = s.torques(-rates / t);
  // The torques are affine in the share x of that deceleration: the largest x within the bound
  // (at least 5 %: a motor already beyond its bound at constant speed still brakes).
  const Vector3 torque_max = b.torqueMax(p);
  double x = 1.0;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(hold[i]) < torque_max[i]) {
      x = std::min({x, affineUpTo(hold[i], full[i], torque_max[i], 1.0),
                    affineUpTo(-hold[i], -full[i], torque_max[i], 1.0)});
    }
  }
  return std::max(x, 0.05) * accel_max;
}

// stoppingMargin with the coordinates' rates qd = N(c) rates given (linear in the rates: the
// limiter blends them along its step instead of computing N for each).
double stoppingMargin(const RobotParams& p, const Configuration& c, const Vector3& rates,
                      const Vector8& qd, const Vector3& braking, double dt) {
  // The rates hold for the period; then the direction-keeping ramp lasts the slowest axis' time,
  // over which the coordinates move by their rates times half of it. (Without the period, a
  // creep slow enough to stop at once would never be seen to lessen the margin.)
  const double t = rampTime(rates, braking);
  if (t == 0.0) return tipoverMargin(p, c);
  Configuration at_rest = c;
  at_rest.q += (dt + 0.5 * t) * qd;
  return tipoverMargin(p, at_rest);
}

// The first bound of b the demand of holding the axis rates nu (coordinate rates qd at c)
// crosses at the configuration they reach in `lookahead` [s] (kNone for none, or at rest).
Bound crossedAhead(const RobotParams& p, const Configuration& c, const Vector3& nu,
                   const Vector8& qd, double lookahead, const DynamicBounds& b) {
  if (!(lookahead > 0.0) || nu.isZero()) return Bound::kNone;
  Configuration later = c;
  later.q += lookahead * qd;
  const DemandAt there(p, later, nu, DemandAt::Predictions::kOne);
  return toBound(there.crossed(there.demand(Vector3::Zero()), b));
}

// The largest share s of the step from `previous` to `limited` whose response of the PLC's loops
// keeps b: torques u_measured + s kp (limited - previous), their accelerations by the forward
// dynamics at `now` (the prediction's affine map u = A a + u0 inverted). Share 1 (no bound)
// where even s = 0 crosses one.
DemandAt::Share loopShare(const RobotParams& p, const DemandAt& now, const Vector3& previous,
                          const Vector3& limited, const DriveFeedback& feedback,
                          const DynamicBounds& b) {
  const Vector3 u0 = now.torques(Vector3::Zero());
  Matrix3 A;
  for (int i = 0; i < 3; ++i) A.col(i) = now.torques(Vector3::Unit(i)) - u0;
  const SmallLu<3> lu(A);
  const Vector3 kp(p.wheel_kp, p.wheel_kp, p.platform_kp);
  const Prediction held = now.predict(lu.solve(feedback.torque - u0));
  if (now.crossed(now.demand(held), b) != DemandBound::kNone) return {};
  const Vector3 u1 = feedback.torque + kp.cwiseProduct(limited - previous);
  return now.largestShare(held, now.predict(lu.solve(u1 - u0)), b);
}

}  // namespace

double stoppingMargin(const RobotParams& p, const Configuration& c, const Vector3& rates,
                      const Vector3& braking, double dt) {
  return stoppingMargin(p, c, rates, ratesFromAxes(p, c, rates), braking, dt);
}

Vector3 brakingDeceleration(const RobotParams& p, const Configuration& c, const Vector3& nu,
                            const Vector3& along, const Vector3& accel_max,
                            const DynamicBounds& b) {
  if (!c.q.allFinite() || !nu.allFinite() || !along.allFinite()) {
    throw std::invalid_argument("brakingDeceleration: non-finite input");
  }
  return braking(p, DemandAt(p, c, nu, DemandAt::Predictions::kOne), along, accel_max, b);
}

DynamicLimited limitDynamics(const RobotParams& p, const Configuration& c, const Vector3& previous,
                             const Vector3& limited, const Vector3& accel_max, double dt,
                             const DynamicBounds& b, double lookahead,
                             const DriveFeedback* feedback) {
  if (!c.q.allFinite() || !previous.allFinite() || !limited.allFinite() || !accel_max.allFinite() ||
      !(accel_max.minCoeff() > 0.0) || !(dt > 0.0) || !std::isfinite(dt) || !(lookahead >= 0.0) ||
      !std::isfinite(lookahead) || (feedback && !feedback->torque.allFinite())) {
    throw std::invalid_argument(
        "limitDynamics: non-finite input, accel_max <= 0, dt <= 0 or lookahead < 0");
  }
  // Every prediction is made at the rates the period starts from: one factorisation of the
  // dynamics serves them all.
  const DemandAt now(p, c, previous);
  // A platform turning a payload towards an edge, or a turn into one, is stopped before the
  // margin would be crossed, not after.
  // How fast it can brake: the axes' deceleration, as far as the motors' torque bound allows
  // it (a heavy payload on the platform brakes at a fraction of platform_accel_max).
  const Vector3 decel = braking(p, now, limited.isZero() ? previous : limited, accel_max, b);
  // The margin at rest after braking from previous + s (limited - previous).
  const Vector8 qd_limited = ratesFromAxes(p, c, limited);
  auto stopMarginAt = [&](double s) {
    return stoppingMargin(p, c, previous + s * (limited - previous),
                          now.rates() + s * (qd_limited - now.rates()), decel, dt);
  };

  const Prediction step = now.predict((limited - previous) / dt);
  DynamicLimited out;
  out.rates = limited;
  out.demand = now.demand(step);
  out.stop_margin = stopMarginAt(1.0);
  if (!b.enabled) return out;  // the prediction only
  // Where holding the present rates leads within the look-ahead: the demand of a speed grows as
  // the configuration turns under it (the chassis swinging round in pull while the axes' limits
  // hold them back), and found only once holding crosses, the braking comes too late.
  const Bound ahead = crossedAhead(p, c, previous, now.rates(), lookahead, b);
  // What the PLC's loops will do with the step: the largest share whose response keeps the
  // bounds (1 without feedback, or where holding the command crosses under the loops already).
  const DemandAt::Share loops =
      feedback ? loopShare(p, now, previous, limited, *feedback, b) : DemandAt::Share{};
  if (ahead == Bound::kNone && loops.s == 1.0 && now.crossed(out.demand, b) == DemandBound::kNone &&
      !(out.stop_margin < b.margin && out.stop_margin < now.marginBound(b))) {
    return out;  // the identity: nothing acts
  }
  out.limited = true;
  const Prediction hold = now.predict(Vector3::Zero());
  Bound hold_crossed = toBound(now.crossed(now.demand(hold), b));
  // The margin at rest braking from the present rates (NaN where holding crosses already).
  const double stop_hold = hold_crossed == Bound::kNone ? stopMarginAt(0.0) : std::nan("");
  if (stop_hold < now.marginBound(b)) {
    hold_crossed = Bound::kTipover;  // even braking now ends beyond the margin: brake now
  }
  if (hold_crossed == Bound::kNone && ahead != Bound::kNone) {
    hold_crossed = ahead;  // holding crosses within the look-ahead: the speed is the cause
    out.ahead = true;
  }
  if (hold_crossed != Bound::kNone) {
    // The speed is the cause: it comes down at the deceleration the motors' torque bound allows
    // (brakingDeceleration: accel_max where they can; a command faster than the motors can
    // follow would leave the robot turning on past it, and predict torques it cannot have),
    // in the direction the command now asks for: the new rates are the kinematic limiter's,
    // scaled to a time to rest shorter by the period than the present rates' (or theirs, where
    // the command slows faster). The braking is not limited in turn where holding crosses now:
    // it adds its own inertial forces, but holding on keeps the robot where the bound is crossed
    // (where it crosses only within the look-ahead, it is, below). Braking along the
    // present rates instead, the uncompensated reversal's swing went on at the rates it had
    // when holding crossed the traction bound, and the wheels slid 3 times as far (odometry
    // 0.22 m off the truth at the end, against 0.03 m; docs/model.md#the-dynamic-limiter).
    out.slowing = true;
    out.acting = hold_crossed;
    const Vector3 slow = limited.isZero() ? decel : braking(p, now, previous, accel_max, b);
    const double t = rampTime(previous, slow);  // > 0: holding crossed a bound
    const double t_new = std::max(0.0, t - dt), t_limited = rampTime(limited, slow);
    const Vector3 target = t_limited > t_new ? (limited * (t_new / t_limited)).eval() : limited;
    // The step there at most the axes' accel_max (drive_node's kinematic limiter has kept the
    // command within them; the runner's pipeline has no acceleration limits).
    const Vector3 step = target - previous;
    const double k = std::min(1.0, (accel_max * dt).cwiseQuotient(step.cwiseAbs()).minCoeff());
    out.rates = k < 1.0 ? (previous + k * step).eval() : target;
    out.scale = 0.0;  // the step is replaced
    Prediction braking_step = now.predict((out.rates - previous) / dt);
    if (out.ahead) {  // holding keeps the bounds now: so does the braking, as far as it can
      const double s = now.largestShare(hold, braking_step, b).s;
      out.rates = previous + s * (out.rates - previous);
      braking_step = DemandAt::blend(hold, braking_step, s);
    }
    out.demand = now.demand(braking_step);
    out.stop_margin = stoppingMargin(p, c, out.rates, decel, dt);
    return out;
  }
  // The torques, the edges' distances and traction use of the step's share (DemandAt::
  // largestShare); then the margin at rest after braking, by bisection too (holding keeps it,
  // as checked above).
  const DemandAt::Share share = now.largestShare(hold, step, b);
  double hi = std::min(share.s, loops.s);
  Bound acting = toBound(share.s <= loops.s ? share.acting : loops.acting);
  double stop_margin = hi == 1.0 ? out.stop_margin : stopMarginAt(hi);
  if (stop_margin < now.marginBound(b)) {
    double lo = 0.0;
    stop_margin = stop_hold;  // keeps the bound, as checked above
    while (hi - lo > 1e-6) {
      const double mid = 0.5 * (lo + hi);
      const double m = stopMarginAt(mid);
      if (m < now.marginBound(b)) {
        hi = mid;
      } else {
        lo = mid;
        stop_margin = m;
      }
    }
    hi = lo;
    acting = Bound::kTipover;
  }
  out.scale = hi;
  out.acting = acting;
  out.rates = previous + hi * (limited - previous);
  out.demand = now.demand(DemandAt::blend(hold, step, hi));
  out.stop_margin = stop_margin;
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
