#include "offset_diff_drive/planner.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace odd {
namespace {

std::string metres(double d) {
  std::ostringstream os;
  os.precision(3);
  os << d << " m";
  return os.str();
}

}  // namespace

void PlannerSettings::validate() const {
  limits.validate();
  for (const auto& [v, name] : {std::pair{replan_period, "replan_period"},
                                {lookahead, "lookahead"},
                                {xy_tolerance, "xy_tolerance"},
                                {yaw_tolerance, "yaw_tolerance"},
                                {platform_rate_max, "platform_rate_max"},
                                {odom_timeout, "odom_timeout"}}) {
    requirePositive(v, "planner", name);
  }
  requireNonNegative(ramp_length, "planner", "ramp_length");
}

const char* toString(PlannerSettings::Strategy s) {
  return s == PlannerSettings::Strategy::kA ? "A" : "B";
}

Planner::Planner(const RobotParams& p, const PlannerSettings& s) : p_(p), s_(s) {
  p_.validate();
  s_.validate();
}

void Planner::fail(const std::string& why) {
  source_.reset();
  tangent_ = nullptr;
  status_.state = PlannerStatus::State::kFailed;
  status_.reason = why;
}

void Planner::abort(const std::string& why) {
  if (status_.state == PlannerStatus::State::kDriving) fail(why);
}

bool Planner::start(double t, const Configuration& q, Path reference, bool has_yaw, double yaw) {
  const double start_heading = driveHeading(q.thetaC(), s_.drive);
  try {
    if (s_.strategy == PlannerSettings::Strategy::kA) {
      auto a = std::make_unique<TangentArcStrategy>(p_.d1, reference, s_.limits, s_.replan_period,
                                                    s_.lookahead, s_.drive);
      tangent_ = a.get();
      source_ = std::move(a);
    } else {
      // B cannot close on position: its reference must start at the robot, tangent to the
      // chassis' pull (or push) direction.
      Path from_robot(q.p(), start_heading);
      const PathPose first = reference.at(0.0);
      if ((first.position - q.p()).norm() > 0.01 ||
          std::abs(wrapAngle(first.heading - start_heading)) > 1e-3) {
        const auto arcs = biarc(q.p(), start_heading, first.position, first.heading);
        if (!arcs) throw ConfigError("no biarc from the robot's pull direction to the path");
        from_robot.appendSegment(arcs->first);
        from_robot.appendSegment(arcs->second);
      }
      for (const Segment& seg : reference.segments()) from_robot.appendSegment(seg);
      reference = from_robot;
      tangent_ = nullptr;
      source_ = std::make_unique<AxleIcrStrategy>(p_.d1, reference, s_.ramp_length, s_.limits,
                                                  s_.drive);
    }
    // Strategy A plans its first merge now, so that a goal it cannot reach fails at once.
    source_->next(0.0, q, Vec2::Zero());
  } catch (const ConfigError& e) {
    fail(std::string("no path: ") + e.what());
    return false;
  }
  reference_ = std::move(reference);
  has_yaw_ = has_yaw;
  goal_yaw_ = yaw;
  t0_ = t;
  last_replans_ = 0;
  plan_changed_ = true;
  status_ = PlannerStatus{};
  status_.state = PlannerStatus::State::kDriving;
  status_.reason = std::string("driving with strategy ") + toString(s_.strategy);
  return true;
}

bool Planner::setGoal(double t, const Configuration& q, const Pose2& goal) {
  goal_ = Vec2(goal[0], goal[1]);
  const Vec2 d = goal_ - q.p();
  if (!(std::isfinite(goal[0]) && std::isfinite(goal[1]) && std::isfinite(goal[2]))) {
    fail("the goal is not finite");
    return false;
  }
  if (d.norm() <= s_.xy_tolerance) {
    // Already there: only the platform's heading remains (a turn in place).
    source_.reset();
    tangent_ = nullptr;
    reference_ = Path();
    has_yaw_ = true;
    goal_yaw_ = goal[2];
    status_ = PlannerStatus{};
    status_.state = PlannerStatus::State::kDriving;
    status_.reason = "at the goal: turning the platform";
    plan_changed_ = true;
    return true;
  }
  const double direction = std::atan2(d.y(), d.x());
  Path reference(q.p(), direction);
  if (s_.strategy == PlannerSettings::Strategy::kA) {
    reference.append(0.0, d.norm());  // A merges into the straight line from its pull direction
  } else {
    // B follows its reference open loop from the robot: a biarc from the chassis' pull (push)
    // direction to the goal, arriving along the straight direction to it.
    const double heading = driveHeading(q.thetaC(), s_.drive);
    const auto arcs = biarc(q.p(), heading, goal_, direction);
    if (!arcs) {
      fail("no path: no biarc from the chassis' direction of motion to the goal");
      return false;
    }
    reference = Path(q.p(), heading);
    reference.appendSegment(arcs->first);
    reference.appendSegment(arcs->second);
  }
  return start(t, q, reference, true, goal[2]);
}

bool Planner::setPath(double t, const Configuration& q, const std::vector<Pose2>& poses) {
  Path path;
  Vec2 last = Vec2::Zero();
  double last_heading = 0;
  bool first = true;
  for (const Pose2& pose : poses) {
    const Vec2 x(pose[0], pose[1]);
    if (!(x.allFinite() && std::isfinite(pose[2]))) {
      fail("the path has a non-finite pose");
      return false;
    }
    if (first) {
      path = Path(x, pose[2]);
      first = false;
    } else if ((x - last).norm() < 0.01) {
      continue;  // a repeated pose
    } else {
      const auto arcs = biarc(last, last_heading, x, pose[2]);
      if (!arcs) {
        fail("no G1 connection between the path's poses before (" + metres(x.x()) + ", " +
             metres(x.y()) + ")");
        return false;
      }
      path.appendSegment(arcs->first);
      path.appendSegment(arcs->second);
    }
    last = x;
    last_heading = pose[2];
  }
  if (path.empty()) {
    fail("the path has fewer than two distinct poses");
    return false;
  }
  goal_ = last;
  return start(t, q, path, false, 0.0);
}

std::vector<Vec2> Planner::plannedPath() const {
  if (tangent_ && !tangent_->currentPlan().empty()) return tangent_->currentPlan().polyline(0.05);
  if (!reference_.empty()) return reference_.polyline(0.05);
  return {};
}

bool Planner::takePlanChanged() {
  const bool c = plan_changed_;
  plan_changed_ = false;
  return c;
}

Setpoint Planner::next(double t, const Configuration& q, double odom_t, const Vec2& v) {
  Setpoint sp;
  if (status_.state != PlannerStatus::State::kDriving) return sp;
  if (t - odom_t > s_.odom_timeout) {
    fail("odometry stale for " + std::to_string(t - odom_t) + " s: stopped");
    return sp;
  }
  const double tau = t - t0_;
  status_.distance_to_goal = (goal_ - q.p()).norm();
  status_.yaw_error = has_yaw_ ? wrapAngle(goal_yaw_ - q.q[kThetaP]) : 0.0;
  bool moving = false;
  if (source_) {
    status_.path_error = source_->referenceError(tau, q.p());
    moving = tau < source_->duration();
    if (moving) sp = source_->next(tau, q, v);
    const int replans = source_->stats().replans;
    if (replans != last_replans_) plan_changed_ = true;
    last_replans_ = replans;
    status_.replans = replans;
  }
  if (has_yaw_) {
    // The platform turns towards the goal's heading, spread over the time left.
    const double left = source_ && moving ? std::max(source_->duration() - tau, 0.5) : 0.5;
    sp.wp = std::clamp(status_.yaw_error / left, -s_.platform_rate_max, s_.platform_rate_max);
  }
  const bool yaw_ok = std::abs(status_.yaw_error) <= s_.yaw_tolerance;
  if (!moving && yaw_ok) {
    sp = Setpoint{};
    if (status_.distance_to_goal <= s_.xy_tolerance) {
      status_.state = PlannerStatus::State::kArrived;
      status_.reason = "arrived: " + metres(status_.distance_to_goal) + " from the goal";
    } else {
      fail("the path ended " + metres(status_.distance_to_goal) + " from the goal (tolerance " +
           metres(s_.xy_tolerance) + ")");
    }
  }
  return sp;
}

}  // namespace odd
