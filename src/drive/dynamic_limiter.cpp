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
      throw ConfigError(os.str());
    }
  };
  in(torque_fraction, 0.0, 1.0, true, "dynamic_torque_fraction");
  in(traction_use, 0.0, 1.0, true, "dynamic_traction_use_max");
  in(margin, 0.0, 0.5, false, "dynamic_margin_min");
}

namespace {

// The inverse dynamics of one acceleration: torques, multipliers and the zero-moment point,
// each affine in the axis accelerations (so in the step's scale).
struct Prediction {
  Vector3 u;
  Vector5 lambda;
  Support support;
};

Prediction predict(const RobotParams& p, const Configuration& c, const Vector8& qd,
                   const Vector3& axis_accel) {
  const Vector8 qdd = constrainedAcceleration(p, c, qd, axis_accel);
  const InverseSolution inv = inverseDynamics(p, c, qd, qdd, jointFriction(p, qd));
  return {inv.u, inv.lambda, dynamicSupport(p, c, qd, qdd)};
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

// The largest s in [0, hi] with v0 + s (v1 - v0) <= bound, given v0 <= bound.
double upTo(double v0, double v1, double bound, double hi) {
  const double dv = v1 - v0;
  return dv > 0.0 ? std::min(hi, (bound - v0) / dv) : hi;
}

}  // namespace

DynamicDemand predictDemand(const RobotParams& p, const Configuration& c, const Vector3& nu,
                            const Vector3& axis_accel) {
  if (!c.q.allFinite() || !nu.allFinite() || !axis_accel.allFinite()) {
    throw std::invalid_argument("predictDemand: non-finite input");
  }
  return demandOf(p, c, predict(p, c, ratesFromAxes(p, c, nu), axis_accel));
}

DynamicLimited limitDynamics(const RobotParams& p, const Configuration& c, const Vector3& previous,
                             const Vector3& limited, const Vector3& accel_max, double dt,
                             const DynamicBounds& b) {
  if (!c.q.allFinite() || !previous.allFinite() || !limited.allFinite() ||
      !accel_max.allFinite() || !(dt > 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("limitDynamics: non-finite input or dt <= 0");
  }
  const Vector3 torque_max = b.torque_fraction * Vector3(p.wheel_torque_max, p.wheel_torque_max,
                                                         p.platform_torque_max);
  // A robot loaded beyond the margin at rest may still move where that does not lessen it (by
  // more than a micrometre: rounding). The static margin is only needed below the bound.
  double margin = b.margin;
  bool margin_known = false;
  auto marginBound = [&] {
    if (!margin_known) {
      margin = std::min(b.margin, tipoverMargin(p, c) - 1e-6);
      margin_known = true;
    }
    return margin;
  };
  // Which bound a demand crosses (kNone: none).
  auto crossed = [&](const DynamicDemand& d) {
    if ((d.torque.cwiseAbs() - torque_max).maxCoeff() > 0.0) return Bound::kTorque;
    // Before traction: a lifting wheel has none.
    if (d.margin < b.margin && d.margin < marginBound()) return Bound::kTipover;
    if (d.traction_use_max > b.traction_use) return Bound::kTraction;
    return Bound::kNone;
  };

  const Vector8 qd = ratesFromAxes(p, c, previous);
  const Prediction step = predict(p, c, qd, (limited - previous) / dt);
  DynamicLimited out;
  out.rates = limited;
  out.demand = demandOf(p, c, step);
  if (crossed(out.demand) == Bound::kNone) return out;  // the identity: nothing acts
  out.limited = true;
  const Prediction hold = predict(p, c, qd, Vector3::Zero());
  const DynamicDemand at_hold = demandOf(p, c, hold);
  const Bound hold_crossed = crossed(at_hold);
  if (hold_crossed != Bound::kNone) {
    // The speed is the cause: down along the rates' own direction at the axes' deceleration.
    out.slowing = true;
    out.acting = hold_crossed;
    double k = 1.0;
    for (int i = 0; i < 3; ++i) {
      if (previous[i] != 0.0) k = std::min(k, accel_max[i] * dt / std::abs(previous[i]));
    }
    out.rates = (1.0 - k) * previous;
    out.scale = 0.0;  // the step is replaced
    out.demand = demandOf(p, c, predict(p, c, qd, (out.rates - previous) / dt));
    return out;
  }
  // The torques and the edges' distances are affine in the scale s of the step: their bounds
  // give s in closed form. Traction use is not (its normal load moves with s too) but is
  // convex in s: bisection below that.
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
  if (demandOf(p, c, best).traction_use_max > b.traction_use) {
    double lo = 0.0;  // keeps the bound (hold does)
    while (hi - lo > 1e-6) {
      const double mid = 0.5 * (lo + hi);
      (demandOf(p, c, blend(hold, step, mid)).traction_use_max > b.traction_use ? hi : lo) = mid;
    }
    hi = lo;
    acting = Bound::kTraction;
    best = blend(hold, step, hi);
  }
  out.scale = hi;
  out.acting = acting;
  out.rates = previous + hi * (limited - previous);
  out.demand = demandOf(p, c, best);
  return out;
}

}  // namespace odd::drive
