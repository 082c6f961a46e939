#include "offset_diff_drive/path_dynamics.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

namespace odd {

double trailingCasterAngle(const RobotParams& p, const Configuration& c, const Vector3& nu) {
  Configuration at = c;
  auto rate = [&](double beta) {
    at.q[kBeta] = beta;
    return ratesFromAxes(p, at, nu)[kBeta];
  };
  // beta_dot is periodic in beta: the stable zero is where it falls through zero. The search
  // starts at the current angle, so that of two (there is one for a caster) the nearest wins.
  constexpr int kScan = 36;
  const double step = 2.0 * kPi / kScan;
  double best = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < kScan; ++k) {
    for (const int dir : {1, -1}) {
      double lo = c.beta() + dir * k * step, hi = lo + step;
      if (!(rate(lo) > 0.0 && rate(hi) <= 0.0)) continue;
      for (int i = 0; i < 60 && hi - lo > 1e-12; ++i) {
        const double mid = 0.5 * (lo + hi);
        (rate(mid) > 0.0 ? lo : hi) = mid;
      }
      best = 0.5 * (lo + hi);
      break;
    }
    if (!std::isnan(best)) break;
  }
  if (std::isnan(best)) {
    throw std::invalid_argument("trailingCasterAngle: the caster's swivel does not move");
  }
  return best;
}

DynamicBounds PathDynamics::planned() const {
  DynamicBounds b = bounds;
  b.torque_fraction *= headroom;
  b.traction_use *= headroom;
  b.margin /= headroom;
  return b;
}

namespace {

Vector3 unitRates(const RobotParams& p, Drive drive, const DrivenPoint& at) {
  const double heading = at.theta_c + gammaForCurvature(p.d1, at.curvature, drive);
  return axesFromTwist(p, at.theta_c, Vector3(std::cos(heading), std::sin(heading), 0.0));
}

}  // namespace

DrivenState drivenState(const RobotParams& p, Drive drive, const DrivenPath& path, double s,
                        double length, double theta_p) {
  const DrivenPoint here = path(s);
  DrivenState out;
  out.n = unitRates(p, drive, here);
  // Forward where there is room, else backward: the derivative of the axis rates along s.
  constexpr double kStep = 1e-4;  // [m]
  const double ds = s + kStep <= length ? kStep : -kStep;
  out.n_s = (unitRates(p, drive, path(s + ds)) - out.n) / ds;
  out.c = Configuration::fromPose(0.0, 0.0, theta_p, here.theta_c, 0.0);
  // The caster trails behind the swivel: beta from the chassis' straight pull (or push) first.
  out.c.q[kBeta] = trailingCasterAngle(p, out.c, out.n);
  return out;
}

BoundedProfile dynamicProfile(const PathDynamics& d, const DrivenPath& path, double length,
                              double v0, double theta_p, double v_max, double a_max) {
  if (!d.bounds.enabled) {
    return BoundedProfile(
        length, v0, d.ds, [v_max](double) { return v_max; },
        [a_max](double, double) {
          return BoundedProfile::Accelerations{a_max, a_max};
        });
  }
  const RobotParams& p = d.robot;
  const DynamicBounds bounds = d.planned();
  // The profile asks each sample for its speed limit once and for its accelerations twice (the
  // forward and the backward pass): the driven state is worked out once per sample.
  std::map<double, DrivenState> states;
  auto state = [&](double s) -> const DrivenState& {
    auto it = states.find(s);
    if (it == states.end()) {
      it = states.emplace(s, drivenState(p, d.drive, path, s, length, theta_p)).first;
    }
    return it->second;
  };
  // One or three predictions per state: each solved (kOne), cheaper than the affine maps.
  auto keeps = [&](const DrivenState& x, double v) {
    const DemandAt at(p, x.c, v * x.n, DemandAt::Predictions::kOne);
    return at.crossed(at.demand(v * v * x.n_s), bounds) == DemandBound::kNone;
  };
  auto speedMax = [&](double s) {
    const DrivenState& x = state(s);
    if (keeps(x, v_max)) return v_max;
    double lo = 0.0, hi = v_max;
    while (hi - lo > 1e-4 * v_max) {
      const double mid = 0.5 * (lo + hi);
      (keeps(x, mid) ? lo : hi) = mid;
    }
    return std::max(lo, 0.01 * v_max);
  };
  auto accelerations = [&](double s, double v) {
    const DrivenState& x = state(s);
    const DemandAt at(p, x.c, v * x.n, DemandAt::Predictions::kOne);
    const Vector3 hold_accel = v * v * x.n_s;
    const DemandAt::Prediction hold = at.predict(hold_accel);
    BoundedProfile::Accelerations out{0.01 * a_max, 0.01 * a_max};
    if (at.crossed(at.demand(hold), bounds) != DemandBound::kNone) return out;
    auto share = [&](double sign) {
      return at.largestShare(hold, at.predict(hold_accel + sign * a_max * x.n), bounds).s;
    };
    out.accel = std::max(out.accel, share(1.0) * a_max);
    out.decel = std::max(out.decel, share(-1.0) * a_max);
    return out;
  };
  return BoundedProfile(length, v0, d.ds, speedMax, accelerations);
}

}  // namespace odd
