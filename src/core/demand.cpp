#include "offset_diff_drive/demand.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "offset_diff_drive/config/error.h"

namespace odd {

void DynamicBounds::validate(const std::string& owner) const {
  auto in = [&](double v, double lo, double hi, bool open_lo, const char* name) {
    if (!(open_lo ? v > lo : v >= lo) || !(v <= hi)) {
      std::ostringstream os;
      os << owner << ": '" << name << "' must be in " << (open_lo ? "(" : "[") << lo << ", " << hi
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

double affineUpTo(double v0, double v1, double bound, double hi) {
  const double dv = v1 - v0;
  return dv > 0.0 ? std::min(hi, (bound - v0) / dv) : hi;
}

namespace {

const Configuration& finite(const Configuration& c, const Vector3& nu) {
  if (!c.q.allFinite() || !nu.allFinite())
    throw std::invalid_argument("DemandAt: non-finite input");
  return c;
}

}  // namespace

DemandAt::DemandAt(const RobotParams& p, const Configuration& c, const Vector3& nu, Predictions how)
    : p_(p), c_(finite(c, nu)), qd_(ratesFromAxes(p, c, nu)), dirs_(contactDirections(c)) {
  const InverseDynamicsAt dynamics(p, c_, qd_, jointFriction(p, qd_));
  if (how == Predictions::kOne) {
    dynamics_ = dynamics;
    return;
  }
  const InverseDynamicsAt::Affine d = dynamics.affine();
  const SupportMap s = dynamicSupportMap(p, c_, qd_);
  zero_.u = d.solution.col(0).head<3>();
  zero_.lambda = d.solution.col(0).tail<5>();
  zero_.support = s.at_rest_accel;
  zero_.support.zmp += s.zmp_slope * d.qdd.col(0);
  slope_.topRows<8>() = d.solution.rightCols<3>();
  slope_.bottomRows<2>() = s.zmp_slope * d.qdd.rightCols<3>();
}

DemandAt::Prediction DemandAt::predict(const Vector3& axis_accel) const {
  if (!axis_accel.allFinite()) throw std::invalid_argument("DemandAt: non-finite acceleration");
  if (dynamics_) {
    const Vector8 qdd = dynamics_->acceleration(axis_accel);
    const InverseSolution inv = dynamics_->solve(qdd);
    return {inv.u, inv.lambda, dynamicSupport(p_, c_, qd_, qdd)};
  }
  Prediction x = zero_;
  x.u += slope_.topRows<3>() * axis_accel;
  x.lambda += slope_.middleRows<5>(3) * axis_accel;
  x.support.zmp += slope_.bottomRows<2>() * axis_accel;
  return x;
}

Vector3 DemandAt::torques(const Vector3& axis_accel) const {
  return predict(axis_accel).u;
}

DynamicDemand DemandAt::demand(const Prediction& x) const {
  const ContactForces f = contactForces(p_, dirs_, x.lambda, normalLoads(p_, x.support));
  DynamicDemand d;
  d.torque = x.u;
  d.normal = f.normal;
  d.traction_use = f.traction_use;
  d.traction_use_max = f.traction_use_max;
  d.margin = x.support.tipoverMargin();
  d.zmp = x.support.zmp;
  d.zmp_base = rotate(d.zmp - c_.p(), -c_.q[kThetaP]);
  return d;
}

DemandAt::Prediction DemandAt::blend(const Prediction& x0, const Prediction& x1, double s) {
  Prediction x = x0;
  x.u += s * (x1.u - x0.u);
  x.lambda += s * (x1.lambda - x0.lambda);
  x.support.zmp += s * (x1.support.zmp - x0.support.zmp);
  return x;
}

double DemandAt::marginBound(const DynamicBounds& b) const {
  if (std::isnan(static_margin_)) static_margin_ = tipoverMargin(p_, c_);
  return std::min(b.margin, static_margin_ - 1e-9);
}

DemandBound DemandAt::crossed(const DynamicDemand& d, const DynamicBounds& b) const {
  if ((d.torque.cwiseAbs() - b.torqueMax(p_)).maxCoeff() > 0.0) return DemandBound::kTorque;
  if (d.margin < b.margin && d.margin < marginBound(b)) return DemandBound::kTipover;
  if (std::isfinite(d.traction_use_max) && d.traction_use_max > b.traction_use) {
    return DemandBound::kTraction;
  }
  return DemandBound::kNone;
}

DemandAt::Share DemandAt::largestShare(const Prediction& from, const Prediction& to,
                                       const DynamicBounds& b) const {
  Share out;
  auto narrow = [&](double s, DemandBound bound) {
    if (s < out.s) {
      out.s = std::max(0.0, s);
      out.acting = bound;
    }
  };
  const Vector3 torque_max = b.torqueMax(p_);
  for (int i = 0; i < 3; ++i) {
    const double u0 = from.u[i], u1 = to.u[i];
    narrow(
        std::min(affineUpTo(u0, u1, torque_max[i], 1.0), affineUpTo(-u0, -u1, torque_max[i], 1.0)),
        DemandBound::kTorque);
  }
  const std::array<double, 3> e0 = from.support.edgeDistances(), e1 = to.support.edgeDistances();
  for (int k = 0; k < 3; ++k) {
    narrow(affineUpTo(-e0[k], -e1[k], -marginBound(b), 1.0), DemandBound::kTipover);
  }
  // Traction use along the step: the multipliers and the normal loads (the weight times the
  // zero-moment point's barycentric coordinates) are affine in s, the directions fixed.
  const std::array<double, 3> n0 = normalLoads(p_, from.support), n1 = normalLoads(p_, to.support);
  // How far beyond the bound traction use is at s (> 0: it slides; a contact without load,
  // whose use is infinite, is the margin's to judge, as in crossed()).
  auto excess = [&](double s) {
    const std::array<double, 3> n = {n0[0] + s * (n1[0] - n0[0]), n0[1] + s * (n1[1] - n0[1]),
                                     n0[2] + s * (n1[2] - n0[2])};
    const double use =
        contactForces(p_, dirs_, from.lambda + s * (to.lambda - from.lambda), n).traction_use_max;
    return std::isfinite(use) ? use - b.traction_use : -b.traction_use;
  };
  double hi = out.s, g_hi = excess(hi);
  if (g_hi > 0.0) {
    // The crossing in [0, hi] (`from` keeps the bound) to 1e-6 by the Illinois method: the
    // secant through the bracket's ends, the end that stays halved in weight so that both ends
    // close in (a bracket like bisection's, in fewer evaluations: the limiter while limiting
    // went from 4.8-5.1 to 2.8 us with it and the margin at rest computed once per share).
    double lo = 0.0, g_lo = excess(lo);
    int kept = 0;  // which end the last step kept: -1 lo, +1 hi
    while (hi - lo > 1e-6) {
      double mid = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
      if (!(mid > lo && mid < hi)) mid = 0.5 * (lo + hi);
      const double g = excess(mid);
      if (g > 0.0) {
        hi = mid;
        g_hi = g;
        if (kept == -1) g_lo *= 0.5;
        kept = -1;
      } else {
        lo = mid;
        g_lo = g;
        if (kept == 1) g_hi *= 0.5;
        kept = 1;
      }
    }
    out.s = lo;
    out.acting = DemandBound::kTraction;
  }
  return out;
}

DynamicDemand predictDemand(const RobotParams& p, const Configuration& c, const Vector3& nu,
                            const Vector3& axis_accel) {
  if (!axis_accel.allFinite()) throw std::invalid_argument("predictDemand: non-finite input");
  return DemandAt(p, c, nu, DemandAt::Predictions::kOne).demand(axis_accel);
}

}  // namespace odd
