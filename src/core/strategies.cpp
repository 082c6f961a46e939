#include "offset_diff_drive/strategies.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "offset_diff_drive/params.h"

namespace odd {
namespace {

constexpr double kTiny = 1e-12;

// Commanded speed over [t, t + dt): the distance the profile covers divided by dt, so that the
// distance travelled per period is exactly the profile's.
double periodSpeed(const SpeedProfile& p, double t, double dt) {
  return (p.s(t + dt) - p.s(t)) / dt;
}

void checkRadiusRule(const Path& path, double d1, double margin, const char* what) {
  if (path.minRadius() >= margin * d1) return;
  for (const Segment& seg : path.segments()) {
    if (std::abs(seg.curvature) * path.minRadius() < 1.0 - 1e-12) continue;
    std::ostringstream os;
    os.precision(3);
    os << what << ": an arc of radius " << path.minRadius() << " m from (" << seg.start.x() << ", "
       << seg.start.y() << ") m breaks the radius rule (>= " << margin << " x d1 = " << margin * d1
       << " m)";
    throw config::Error(os.str());
  }
}

// The profile of a path of `length` from v0 under the limits: the trapezoid, or bounded by the
// dynamics along the driven path.
std::shared_ptr<const SpeedProfile> profileFor(const StrategyLimits& l, const DrivenPath& path,
                                               double length, double v0, double theta_p) {
  if (!l.dynamics) return std::make_shared<TrapezoidalProfile>(length, v0, l.v_max, l.a_max);
  return std::make_shared<BoundedProfile>(
      dynamicProfile(*l.dynamics, path, length, v0, theta_p, l.v_max, l.a_max));
}

}  // namespace

// ------------------------------------------------------------------------------------------
VelocityProfile::VelocityProfile(std::vector<Breakpoint> points, const Vec2& p0)
    : points_(std::move(points)) {
  if (points_.size() < 2) throw config::Error("velocity profile: needs at least two breakpoints");
  if (points_.front().t != 0.0) throw config::Error("velocity profile: must start at t = 0");
  for (size_t i = 0; i < points_.size(); ++i) {
    const Breakpoint& b = points_[i];
    if (!std::isfinite(b.t) || !b.v.allFinite() || !std::isfinite(b.wp)) {
      throw config::Error("velocity profile: breakpoint " + std::to_string(i) +
                          " has a non-finite value");
    }
    if (i > 0 && !(b.t >= points_[i - 1].t)) {
      throw config::Error("velocity profile: breakpoint times must not decrease (breakpoint " +
                          std::to_string(i) + ")");
    }
  }
  if (!(points_.back().t > 0.0)) throw config::Error("velocity profile: duration must be > 0");
  positions_.push_back(p0);
  for (size_t i = 1; i < points_.size(); ++i) {
    const double h = points_[i].t - points_[i - 1].t;
    positions_.push_back(positions_.back() + 0.5 * h * (points_[i].v + points_[i - 1].v));
  }
}

VelocityProfile VelocityProfile::trapezoid(double direction, double speed, double duration,
                                           double ramp_fraction, const Vec2& p0) {
  if (!(duration > 0.0 && std::isfinite(duration)) ||
      !(ramp_fraction > 0.0 && ramp_fraction <= 0.5) || !std::isfinite(speed) ||
      !std::isfinite(direction)) {
    throw config::Error("trapezoid: needs duration > 0, ramp_fraction in (0, 0.5], finite speed");
  }
  const Vec2 v = speed * unit(direction);
  const double tr = ramp_fraction * duration;
  return VelocityProfile({{0.0, Vec2::Zero(), 0.0},
                          {tr, v, 0.0},
                          {duration - tr, v, 0.0},
                          {duration, Vec2::Zero(), 0.0}},
                         p0);
}

size_t VelocityProfile::segmentAt(double t) const {
  // Last breakpoint with time <= t, so that at a step the value after it applies.
  const auto it = std::upper_bound(points_.begin(), points_.end(), t,
                                   [](double x, const Breakpoint& b) { return x < b.t; });
  const size_t i = it == points_.begin() ? 0 : static_cast<size_t>(it - points_.begin()) - 1;
  return std::min(i, points_.size() - 2);
}

Setpoint VelocityProfile::at(double t) const {
  if (t >= points_.back().t) return {points_.back().v, points_.back().wp, 0.0};
  const size_t i = segmentAt(std::max(t, 0.0));
  const Breakpoint &a = points_[i], &b = points_[i + 1];
  const double h = b.t - a.t;
  const double u = h > 0.0 ? std::clamp((t - a.t) / h, 0.0, 1.0) : 1.0;
  Setpoint s;
  s.v = a.v + u * (b.v - a.v);
  s.wp = a.wp + u * (b.wp - a.wp);
  const double v2 = s.v.squaredNorm();
  if (h > 0.0 && v2 > 1e-18) s.omega = cross(s.v, (b.v - a.v) / h) / v2;
  return s;
}

Setpoint VelocityProfile::next(double t, const Configuration&, const Vec2&) {
  return at(t);
}

Vec2 VelocityProfile::intendedPosition(double t) const {
  if (t <= 0.0) return positions_.front();
  if (t >= points_.back().t) return positions_.back();
  const size_t i = segmentAt(t);
  const double tau = t - points_[i].t;
  const Vec2 v_t = at(t).v;
  return positions_[i] + 0.5 * tau * (points_[i].v + v_t);  // exact for linear v
}

double VelocityProfile::referenceError(double t, const Vec2& p) const {
  return (p - intendedPosition(t)).norm();
}

std::vector<Vec2> VelocityProfile::referencePolyline() const {
  std::vector<Vec2> pts;
  const double T = duration();
  const int n = 400;
  for (int i = 0; i <= n; ++i) pts.push_back(intendedPosition(T * i / n));
  return pts;
}

// ------------------------------------------------------------------------------------------
void StrategyLimits::validate() const {
  requirePositive(v_max, "strategy", "v_max");
  requirePositive(a_max, "strategy", "a_max");
  requirePositive(dt, "strategy", "dt");
  if (!(radius_margin >= 1.0 && std::isfinite(radius_margin))) {
    throw config::Error("strategy: 'radius_margin' must be >= 1 (radii not below d1), got " +
                        std::to_string(radius_margin));
  }
}

// ------------------------------------------------------------------------------------------
AxleIcrStrategy::AxleIcrStrategy(double d1, Path reference, double ramp_length,
                                 const StrategyLimits& limits, Drive drive, double v0)
    : d1_(d1), reference_(std::move(reference)), limits_(limits), drive_(drive), v0_(v0) {
  limits_.validate();
  if (reference_.empty()) throw config::Error("strategy B: the reference path is empty");
  requireNonNegative(ramp_length, "strategy B", "ramp_length");
  requireNonNegative(v0, "strategy B", "v0");
  // Each junction's ramp, at most the shorter segment there: half of it lies on each, so the
  // ramps at the two ends of a segment do not overlap.
  const auto& segs = reference_.segments();
  ramps_.assign(segs.size(), 0.0);
  for (size_t i = 1; i < segs.size(); ++i) {
    ramps_[i] = std::min({ramp_length, segs[i - 1].length, segs[i].length});
  }
  checkRadiusRule(reference_, d1_, limits_.radius_margin, "strategy B");
  profile_ =
      std::make_shared<TrapezoidalProfile>(reference_.length(), v0_, limits_.v_max, limits_.a_max);
}

double AxleIcrStrategy::curvature(double s) const {
  const auto& segs = reference_.segments();
  for (size_t i = 1; i < segs.size(); ++i) {
    const double half = 0.5 * ramps_[i];
    const double sj = reference_.segmentStart(i);
    if (half > 0.0 && s >= sj - half && s < sj + half) {
      const double u = (s - (sj - half)) / ramps_[i];
      return segs[i - 1].curvature + u * (segs[i].curvature - segs[i - 1].curvature);
    }
  }
  return reference_.at(s).curvature;
}

Setpoint AxleIcrStrategy::next(double t, const Configuration& c, const Vec2&) {
  if (!profiled_ && limits_.dynamics) {
    // The chassis turns with the commanded curvature from its heading now (drivenTrack's
    // midpoint rule on 1 cm steps, tabled once).
    const double length = reference_.length();
    const int n = std::max(1, static_cast<int>(std::ceil(length / 0.01)));
    const double h = length / n;
    std::vector<double> theta_c(n + 1, c.thetaC());
    for (int i = 0; i < n; ++i) theta_c[i + 1] = theta_c[i] + h * curvature((i + 0.5) * h);
    auto path = [this, theta_c, h, n](double s) {
      const int i = std::clamp(static_cast<int>(s / h), 0, n);
      const double kappa = curvature(s);
      return DrivenPoint{theta_c[i] + (s - i * h) * curvature(0.5 * (i * h + s)), kappa};
    };
    profile_ = profileFor(limits_, path, length, v0_, c.q[kThetaP]);
  }
  profiled_ = true;
  Setpoint sp;
  const double speed = periodSpeed(*profile_, t, limits_.dt);
  if (speed <= 0.0) return sp;
  const double kappa = curvature(0.5 * (profile_->s(t) + profile_->s(t + limits_.dt)));
  // Centre of the arc on the axle line: gamma = gamma_goal (eq. 22 with omega = c kappa);
  // |d1 kappa| < 1 by the radius rule checked at construction.
  const double gamma = gammaForCurvature(d1_, kappa, drive_);
  sp.v = speed * unit(c.thetaC() + gamma);
  sp.omega = speed * kappa;
  return sp;
}

std::vector<Vec2> AxleIcrStrategy::drivenTrack(const Vec2& p0, double theta_c0,
                                               double step) const {
  const double length = reference_.length();
  const int n = std::max(1, static_cast<int>(std::ceil(length / step)));
  const double ds = length / n;
  std::vector<Vec2> track{p0};
  track.reserve(n + 1);
  Vec2 p = p0;
  double theta_c = theta_c0;
  for (int i = 0; i < n; ++i) {
    const double kappa = curvature((i + 0.5) * ds);
    const double mid = theta_c + 0.5 * ds * kappa;  // the chassis at the step's middle
    p += ds * unit(mid + gammaForCurvature(d1_, kappa, drive_));
    theta_c += ds * kappa;
    track.push_back(p);
  }
  return track;
}

double AxleIcrStrategy::referenceError(double, const Vec2& p) const {
  double d;
  reference_.closest(p, &d);
  return d;
}

SourceStats AxleIcrStrategy::stats() const {
  SourceStats s;
  s.min_planned_radius = reference_.minRadius();
  return s;
}

// ------------------------------------------------------------------------------------------
TangentArcStrategy::TangentArcStrategy(double d1, Path reference, const StrategyLimits& limits,
                                       double replan_period, double lookahead, Drive drive,
                                       double v0)
    : d1_(d1),
      reference_(std::move(reference)),
      limits_(limits),
      replan_period_(replan_period),
      lookahead_(lookahead),
      drive_(drive),
      v0_(v0) {
  limits_.validate();
  if (reference_.empty()) throw config::Error("strategy A: the reference path is empty");
  requirePositive(replan_period, "strategy A", "replan_period");
  requirePositive(lookahead, "strategy A", "lookahead");
  requireNonNegative(v0, "strategy A", "v0");
  checkRadiusRule(reference_, d1_, limits_.radius_margin, "strategy A reference");
  stats_.min_planned_radius = std::numeric_limits<double>::infinity();
}

double TangentArcStrategy::duration() const {
  return planned_ ? t_plan_ + profile_->duration()
                  : TrapezoidalProfile(reference_.length(), v0_, limits_.v_max, limits_.a_max)
                        .duration();
}

bool TangentArcStrategy::plan(double t, const Vec2& position, double heading, double speed) {
  const double min_radius = limits_.radius_margin * d1_;
  double dist;
  const double s_c = reference_.closest(position, &dist);
  const PathPose here = reference_.at(s_c);
  Path next;
  if (dist < 1e-9 && std::abs(wrapAngle(heading - here.heading)) < 1e-9) {
    next = reference_.tail(s_c);  // already on the reference and tangent to it
  } else {
    // The biarc from `from` (after the pieces of `candidate`) into the reference at s_t, or
    // nothing where one of its arcs is tighter than `radius`.
    const auto merge = [&](Path candidate, const PathPose& from, double s_t, double radius) {
      const PathPose target = reference_.at(s_t);
      const auto arcs = biarc(from.position, from.heading, target.position, target.heading);
      if (!arcs ||
          1.0 / std::max(std::abs(arcs->first.curvature), std::abs(arcs->second.curvature)) <
              radius) {
        return Path();
      }
      candidate.appendSegment(arcs->first);
      candidate.appendSegment(arcs->second);
      const Path rest = reference_.tail(s_t);
      for (const Segment& s : rest.segments()) candidate.appendSegment(s);
      return candidate;
    };
    std::vector<double> targets;
    for (int k = 0; k < 6; ++k) {
      targets.push_back(std::min(s_c + lookahead_ * std::pow(2.0, k), reference_.length()));
      if (targets.back() >= reference_.length()) break;
    }
    const PathPose here_now{position, heading, 0.0};
    for (size_t k = 0; k < targets.size() && next.empty(); ++k) {
      next = merge(Path(position, heading), here_now, targets[k], min_radius);
    }
    // Where the first plan finds no biarc from here that keeps the rule (a path from the robot
    // running against its drive direction, or across it): a turn on the tightest circle first,
    // by 45 to 315 deg to either side, then a biarc no tighter than twice the rule's radius (two
    // arcs at the tightest, one each way, swung the chassis round): the shortest such. It
    // becomes the reference, so that the replans merge into the turn under way (a replan that
    // finds no merge keeps the plan, as always: choosing a turn anew swung the chassis round).
    if (next.empty() && !planned_) {
      const double r = min_radius * (1.0 + 1e-9);  // not below the rule by rounding
      for (const double s_t : targets) {
        for (int eighths = 1; eighths <= 7; ++eighths) {
          for (const double side : {1.0, -1.0}) {
            Path turn(position, heading);
            turn.append(side / r, eighths * kPi / 4.0 * r);
            const Path candidate = merge(turn, turn.segments().back().end(), s_t, 2.0 * r);
            if (!candidate.empty() && (next.empty() || candidate.length() < next.length())) {
              next = candidate;
            }
          }
        }
      }
      if (!next.empty()) reference_ = next;
    }
  }
  if (next.empty()) {
    ++stats_.failed_replans;
    return false;
  }
  plan_ = std::move(next);
  // The chassis at gamma_goal from the plan's tangent (compensated).
  auto path = [this](double s) {
    const PathPose pose = plan_.at(s);
    return DrivenPoint{pose.heading - gammaForCurvature(d1_, pose.curvature, drive_),
                       pose.curvature};
  };
  profile_ = profileFor(limits_, path, plan_.length(), speed, theta_p_);
  t_plan_ = t;
  planned_ = true;
  ++stats_.replans;
  stats_.min_planned_radius = std::min(stats_.min_planned_radius, plan_.minRadius());
  return true;
}

Setpoint TangentArcStrategy::sample(double tau) const {
  Setpoint sp;
  const double s0 = profile_->s(tau), s1 = profile_->s(tau + limits_.dt);
  const double speed = (s1 - s0) / limits_.dt;
  if (speed <= 0.0) return sp;
  const PathPose pose = plan_.at(0.5 * (s0 + s1));
  sp.v = speed * unit(pose.heading);
  sp.omega = speed * pose.curvature;
  return sp;
}

Setpoint TangentArcStrategy::next(double t, const Configuration& c, const Vec2& v_last) {
  // Rule 1: the first plan is tangent to the chassis' pure pull (or push) direction.
  const double start_heading = driveHeading(c.thetaC(), drive_);
  theta_p_ = c.q[kThetaP];
  if (!planned_) {
    if (!plan(t, c.p(), start_heading, v0_)) {
      throw config::Error(
          "strategy A: no G1 merge from the start pose into the reference meets the radius rule");
    }
    next_replan_ = t + replan_period_;
  } else if (t >= next_replan_ - kTiny) {
    next_replan_ = t + replan_period_;
    const double s_c = reference_.closest(c.p());
    // Near the end there is nothing left to merge into: finish the current plan.
    if (reference_.length() - s_c > lookahead_) {
      const double heading =
          v_last.norm() > 1e-9 ? std::atan2(v_last.y(), v_last.x()) : start_heading;
      plan(t, c.p(), heading, last_speed_);  // on failure the current plan is kept (counted)
    }
  }
  const Setpoint sp = sample(t - t_plan_);
  last_speed_ = sp.v.norm();
  return sp;
}

std::vector<Setpoint> TangentArcStrategy::plannedStream() const {
  std::vector<Setpoint> out;
  const int n = static_cast<int>(std::ceil(profile_->duration() / limits_.dt));
  out.reserve(n);
  for (int i = 0; i < n; ++i) out.push_back(sample(i * limits_.dt));
  return out;
}

double TangentArcStrategy::referenceError(double, const Vec2& p) const {
  double d;
  reference_.closest(p, &d);
  return d;
}

}  // namespace odd
