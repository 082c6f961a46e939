#include "offset_diff_drive/planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "offset_diff_drive/regions.h"

namespace odd {
namespace {

// [m] points nearer to each other are one (a pose repeated, a plan starting at the robot).
constexpr double kSamePoint = 0.01;

// Three digits, none below the millimetre (a point on an axis computed as 6e-17 m is at 0 m).
std::string metres(double d) {
  std::ostringstream os;
  os.precision(3);
  os << std::round(d * 1000.0) / 1000.0 + 0.0 << " m";
  return os.str();
}

std::string point(const Vec2& x) {
  return "(" + metres(x.x()) + ", " + metres(x.y()) + ")";
}

// Why the biarc from `from` to `to` (biarc()'s pair of arcs) is no piece of a path, if it is
// none: where the second pose lies behind the first and faces nearly its way, the biarc's
// joint lies far off, a loop of any length (946 m in one case). A turn to the second pose at
// the tightest radius needs a circle and three times the distance at most, so a longer biarc
// is refused.
std::optional<std::string> biarcLoopProblem(const std::pair<Segment, Segment>& arcs,
                                            const Vec2& from, const Vec2& to, double min_radius) {
  const double chord = (to - from).norm();
  const double loop = arcs.first.length + arcs.second.length;
  if (loop <= 3.0 * chord + 2.0 * kPi * min_radius) return std::nullopt;
  return "takes a loop of " + metres(loop) + " (" + metres(chord) + " apart)";
}

// The points of a path kept: the first, then each at least kSamePoint from the one kept before it
// (a repeated pose is left out), as indices into xs; or why there are none to drive (a
// non-finite coordinate, fewer than two kept).
std::optional<std::vector<size_t>> distinctPoints(const std::vector<Vec2>& xs, std::string* why) {
  std::vector<size_t> kept;
  for (size_t k = 0; k < xs.size(); ++k) {
    if (!xs[k].allFinite()) {
      *why = "pose " + std::to_string(k) + ": its position is not finite";
      return std::nullopt;
    }
    if (kept.empty() || (xs[k] - xs[kept.back()]).norm() >= kSamePoint) kept.push_back(k);
  }
  if (kept.size() < 2) {
    *why = "the path has fewer than two distinct poses";
    return std::nullopt;
  }
  return kept;
}

// Where strategy B's reference joins `path` from a robot at x driving along `heading` [rad]:
// the path's start, unless that lies behind the robot while the path passes within `lead` [m]
// of it running its way (a path sent again while it is driven, a global planner's replan):
// then `lead` ahead of the nearest point of those stretches (a leg passing the robot the other
// way is not one), at most the path's end, and not within `piece` [m] before the end of a
// segment, whose remainder would shorten the curvature ramps at its ends [m along the path].
// A path that starts at the robot (within 1 cm; setPlan puts a global planner's plan there)
// at another heading is joined `lead` along it: no biarc joins a point to itself.
double joinAt(const Path& path, const Vec2& x, double heading, double lead, double piece) {
  const std::vector<Segment>& segs = path.segments();
  const PathPose start = path.at(0.0);
  double at = -1.0;
  if ((start.position - x).norm() <= kSamePoint &&
      std::abs(wrapAngle(start.heading - heading)) > 1e-3) {
    at = 0.0;  // from the robot, at another heading
  } else {
    if ((start.position - x).dot(unit(heading)) >= 0.0) return 0.0;
    double nearest = lead;
    for (size_t i = 0; i < segs.size(); ++i) {
      double off = 0.0;
      const double s = segs[i].closest(x, &off);
      if (off <= nearest && std::cos(segs[i].at(s).heading - heading) > 0.0 &&
          (at < 0.0 || off < nearest)) {
        nearest = off;
        at = path.segmentStart(i) + s;
      }
    }
    if (at < 0.0) return 0.0;
  }
  at = std::min(at + lead, path.length());
  for (size_t j = 0; j < segs.size(); ++j) {
    const double end = path.segmentStart(j) + segs[j].length;
    if (at < end) return end - at < piece ? end : at;
  }
  return at;
}

}  // namespace

void PlannerSettings::validate() const {
  limits.validate();
  for (const auto& [v, name] : {std::pair{replan_period, "replan_period"},
                                {lookahead, "lookahead"},
                                {xy_tolerance, "xy_tolerance"},
                                {point_path_tolerance, "point_path_tolerance"},
                                {yaw_tolerance, "yaw_tolerance"},
                                {platform_rate_max, "platform_rate_max"},
                                {odom_timeout, "odom_timeout"}}) {
    requirePositive(v, "planner", name);
  }
  requireNonNegative(ramp_length, "planner", "ramp_length");
  requireNonNegative(moving_speed, "planner", "moving_speed");
  dynamics.validate("planner");
  if (!(gamma_offset_max > 0.0 && gamma_offset_max < kPi / 2.0)) {
    throw config::Error("planner: 'gamma_offset_max' must be in (0, 90) deg, got " +
                        std::to_string(rad2deg(gamma_offset_max)) + " deg");
  }
}

double PlannerSettings::minRadius(double d1) const {
  return d1 * std::max(limits.radius_margin, 1.0 / std::sin(gamma_offset_max));
}

const char* toString(PlannerSettings::Strategy s) {
  return s == PlannerSettings::Strategy::kA ? "A" : "B";
}

const char* toString(PlannerStatus::State s) {
  switch (s) {
    case PlannerStatus::State::kIdle:
      return "idle";
    case PlannerStatus::State::kDriving:
      return "driving";
    case PlannerStatus::State::kArrived:
      return "arrived";
    case PlannerStatus::State::kFailed:
      return "failed";
    case PlannerStatus::State::kCancelled:
      return "cancelled";
  }
  return "?";
}

Planner::Planner(const RobotParams& p, const PlannerSettings& s) : s_(s) {
  p.validate();
  s_.validate();
  useRobot(p);
  // One radius for every arc a strategy plans or checks (the merges of A, the reference of B):
  // the radius rule with gamma_offset_max folded in.
  s_.limits.radius_margin = s_.minRadius(p_.d1) / p_.d1;
}

void Planner::useRobot(const RobotParams& p) {
  p_ = p;
  if (s_.dynamics.enabled) {
    auto d = std::make_shared<PathDynamics>();
    d->robot = p_;
    d->bounds = s_.dynamics;
    d->drive = s_.drive;
    s_.limits.dynamics = std::move(d);
  }
}

bool Planner::followPayload(double mass, double x, double y, double height) {
  if (mass == p_.payload_mass && x == p_.payload_x && y == p_.payload_y && height == p_.h_payload) {
    return false;
  }
  useRobot(p_.withPayload(mass, x, y, height));
  return true;
}

void Planner::fail(const std::string& why) {
  source_.reset();
  tangent_ = nullptr;
  status_.state = PlannerStatus::State::kFailed;
  status_.reason = why;
}

void Planner::refuse(const std::string& why) {
  status_ = PlannerStatus{};  // nothing of the goal before: its distance, errors, replans
  fail(why);
}

void Planner::abort(const std::string& why) {
  if (status_.state == PlannerStatus::State::kDriving) fail(why);
}

bool Planner::cancel(const std::string& why) {
  if (status_.state != PlannerStatus::State::kDriving) return false;
  source_.reset();
  tangent_ = nullptr;
  status_.state = PlannerStatus::State::kCancelled;
  status_.reason = why;
  return true;
}

void Planner::observeRegion(const Configuration& q, const Vec2& v) {
  if (!(v.norm() > s_.moving_speed)) return;
  const std::optional<double> gamma = velocityAngle(q.thetaC(), v, s_.moving_speed);
  if (!gamma) return;
  const bool in = s_.drive == Drive::kPull ? std::cos(*gamma) < 0.0 : std::cos(*gamma) > 0.0;
  ++moving_samples_;
  if (in) ++drive_samples_;
  if (status_.in_drive_region && !in) ++status_.drive_exits;
  status_.in_drive_region = in;
  status_.drive_fraction = static_cast<double>(drive_samples_) / moving_samples_;
}

bool Planner::start(double t, const Configuration& q, const Vec2& v, Path reference, bool has_yaw,
                    double yaw) {
  const double start_heading = driveHeading(q.thetaC(), s_.drive);
  // The speed the plan starts from: the robot's along its drive direction (none backwards).
  const double v0 = std::clamp(v.dot(unit(start_heading)), 0.0, s_.limits.v_max);
  try {
    if (s_.strategy == PlannerSettings::Strategy::kA) {
      auto a = std::make_unique<TangentArcStrategy>(p_.d1, reference, s_.limits, s_.replan_period,
                                                    s_.lookahead, s_.drive, v0);
      tangent_ = a.get();
      track_.clear();
      source_ = std::move(a);
    } else {
      // B cannot close on position: its reference must start at the robot, tangent to the
      // chassis' pull (or push) direction, and joins the path by a biarc (joinAt: ahead of the
      // robot where it is along the path already).
      Path from_robot(q.p(), start_heading);
      const double s_join = joinAt(reference, q.p(), start_heading, s_.lookahead, s_.ramp_length);
      const PathPose first = reference.at(s_join);
      if ((first.position - q.p()).norm() > kSamePoint ||
          std::abs(wrapAngle(first.heading - start_heading)) > 1e-3) {
        const char* drive = toString(s_.drive);
        const auto arcs = biarc(q.p(), start_heading, first.position, first.heading);
        if (!arcs) {
          throw config::Error(std::string("no biarc from the robot's ") + drive +
                              " direction to the path");
        }
        if (const auto loop = biarcLoopProblem(*arcs, q.p(), first.position, s_.minRadius(p_.d1))) {
          throw config::Error("joining the path at " + point(first.position) + " " + *loop +
                              ": send a path that starts ahead of the robot");
        }
        from_robot.appendSegment(arcs->first);
        from_robot.appendSegment(arcs->second);
        if (from_robot.minRadius() < s_.minRadius(p_.d1)) {
          // The arcs widen with the distance to the join: joined at its start, the path could
          // start farther ahead; joined lookahead along it, a longer lookahead would do.
          const std::string remedy =
              s_join == 0.0
                  ? "which need more room: send a path that starts farther ahead of the robot"
                  : "too tight for this one lookahead (" + metres(s_.lookahead) +
                        ") along it: a longer lookahead joins it more gently";
          throw config::Error("joining the path at " + point(first.position) +
                              " from the robot's " + drive + " direction takes an arc of radius " +
                              metres(from_robot.minRadius()) + ", under the radius rule's " +
                              metres(s_.minRadius(p_.d1)) +
                              ": strategy B joins a path by two arcs from the robot's " + drive +
                              " direction, " + remedy + "; strategy A turns onto it first");
        }
      }
      const Path rest = reference.tail(s_join);
      for (const Segment& seg : rest.segments()) from_robot.appendSegment(seg);
      reference = from_robot;
      tangent_ = nullptr;
      auto b = std::make_unique<AxleIcrStrategy>(p_.d1, reference, s_.ramp_length, s_.limits,
                                                 s_.drive, v0);
      track_ = b->drivenTrack(q.p(), q.thetaC(), 0.05);
      source_ = std::move(b);
    }
    // Strategy A plans its first merge now, so that a goal it cannot reach fails at once.
    source_->next(0.0, q, Vec2::Zero());
  } catch (const config::Error& e) {
    refuse(std::string("no path: ") + e.what());
    return false;
  }
  reference_ = std::move(reference);
  has_yaw_ = has_yaw;
  goal_yaw_ = yaw;
  t0_ = t;
  first_period_ = true;
  last_replans_ = 0;
  plan_changed_ = true;
  startStatus(std::string("driving with strategy ") + toString(s_.strategy));
  status_.distance_to_goal = (goal_ - q.p()).norm();  // before the first period, too
  return true;
}

void Planner::atGoal(bool has_yaw, double yaw, const std::string& reason) {
  source_.reset();
  tangent_ = nullptr;
  reference_ = Path();
  has_yaw_ = has_yaw;
  goal_yaw_ = yaw;
  startStatus(reason);
  plan_changed_ = true;
}

void Planner::startStatus(const std::string& reason) {
  status_ = PlannerStatus{};
  status_.state = PlannerStatus::State::kDriving;
  status_.reason = reason;
  moving_samples_ = drive_samples_ = 0;
}

bool Planner::setGoal(double t, const Configuration& q, const Pose2& goal, const Vec2& v) {
  goal_ = Vec2(goal[0], goal[1]);
  const Vec2 d = goal_ - q.p();
  if (!(std::isfinite(goal[0]) && std::isfinite(goal[1]) && std::isfinite(goal[2]))) {
    refuse("the goal is not finite");
    return false;
  }
  if (d.norm() <= s_.xy_tolerance) {
    // Already there: only the platform's heading remains (a turn in place).
    atGoal(true, goal[2], "at the goal: turning the platform");
    return true;
  }
  // Both strategies start along the chassis' drive direction (rule 1), turn on the tightest
  // circle that keeps gamma_goal within gamma_offset_max until they face the goal, and run
  // straight to it: defined for every goal, so no start is in the wrong region for it.
  const double heading = driveHeading(q.thetaC(), s_.drive);
  const double radius = s_.limits.radius_margin * p_.d1 * (1.0 + 1e-9);  // not below the rule
  std::optional<Path> reference = turnThenStraight(q.p(), heading, radius, goal_);
  if (reference && s_.strategy == PlannerSettings::Strategy::kB) {
    // B drives open loop and leaves its reference wherever it turns (its track starts
    // asin(d1 kappa) off the tangent): aim the reference so that the track ends at the goal.
    // The aim turns to the side the plan to the goal turns: for a goal straight behind, an aim
    // on the other side of the line turned the other way, and the aim swung from side to side
    // 7 cm off the goal, never converging.
    const double first_turn = reference->segments().front().curvature;
    const int side = first_turn > 0.0 ? 1 : first_turn < 0.0 ? -1 : 0;
    double best = std::numeric_limits<double>::infinity();
    Vec2 aim = goal_;
    for (int i = 0; i < 12 && best > 1e-3; ++i) {
      const std::optional<Path> candidate = turnThenStraight(q.p(), heading, radius, aim, side);
      if (!candidate) break;
      const AxleIcrStrategy b(p_.d1, *candidate, s_.ramp_length, s_.limits, s_.drive);
      const Vec2 miss = goal_ - b.drivenTrack(q.p(), q.thetaC(), 0.005).back();
      if (miss.norm() < best) {
        best = miss.norm();
        reference = candidate;
      }
      aim += miss;
    }
  }
  if (!reference) {
    refuse("no path from the robot to the goal");
    return false;
  }
  return start(t, q, v, *reference, true, goal[2]);
}

std::optional<std::string> readPathPoses(const std::vector<Vec2>& positions,
                                         const std::vector<PlanarHeading>& headings,
                                         std::vector<double>* tangents) {
  using Kind = PlanarHeading::Kind;
  if (positions.size() != headings.size()) {
    throw std::invalid_argument("readPathPoses: a heading for each position");
  }
  const size_t n = positions.size();
  // global_planner's forward mode: the first pose faces the one `window` on, each other the
  // chord from `window` before it to `window` after it (within the plan), the window
  // (orientation_window_size) as the first pose tells.
  const auto along = [&](size_t from, size_t to, double yaw) {
    const Vec2 chord = positions[to] - positions[from];
    return chord.norm() < 1e-9 ||
           std::abs(wrapAngle(yaw - std::atan2(chord.y(), chord.x()))) < 1e-6;
  };
  size_t window = 0;
  if (n >= 3 && headings[0].kind == Kind::kHeading) {
    for (size_t w = 1; w < n && window == 0; ++w) {
      if (along(0, w, headings[0].yaw)) window = w;
    }
  }
  bool plan = n >= 3;  // no tangents: every pose but the last without one, or forward
  for (size_t k = 0; k < n; ++k) {
    const PlanarHeading& h = headings[k];
    if (h.kind == Kind::kNotFinite || h.kind == Kind::kTilted) {
      return "pose " + std::to_string(k) + ": " + headingProblem(h);
    }
    if (k + 1 < n && !(h.identity || h.kind == Kind::kZero)) {
      plan = plan && window > 0 &&
             along(k >= window ? k - window : 0, std::min(k + window, n - 1), h.yaw);
    }
  }
  tangents->clear();
  if (plan) return std::nullopt;
  for (size_t k = 0; k < n; ++k) {
    if (const char* problem = headingProblem(headings[k])) {
      return "pose " + std::to_string(k) + ": " + problem;
    }
    tangents->push_back(headings[k].yaw);
  }
  return std::nullopt;
}

bool Planner::setPath(double t, const Configuration& q, const std::vector<Pose2>& poses,
                      const Vec2& v) {
  std::vector<Vec2> positions;
  for (const Pose2& pose : poses) {
    if (!std::isfinite(pose[2])) {
      refuse("pose " + std::to_string(positions.size()) + ": its heading is not finite");
      return false;
    }
    positions.emplace_back(pose[0], pose[1]);
  }
  std::string why;
  const std::optional<std::vector<size_t>> kept = distinctPoints(positions, &why);
  if (!kept) {
    refuse(why);
    return false;
  }
  const auto at = [&](size_t k) {
    return "pose " + std::to_string(k) + " at " + point(positions[k]);
  };
  Path path(positions[kept->front()], poses[kept->front()][2]);
  for (size_t i = 1; i < kept->size(); ++i) {
    const size_t a = (*kept)[i - 1], b = (*kept)[i];
    const auto arcs = biarc(positions[a], poses[a][2], positions[b], poses[b][2]);
    if (!arcs) {  // facing the same way, b not ahead; or b on a's line, facing back
      refuse("no biarc joins " + at(a) + " to " + at(b) + " (in odom): " +
             (std::cos(poses[b][2] - poses[a][2]) > 0.0
                  ? "they face the same way and the second does not lie ahead of the first"
                  : "the second faces back along the line between them") +
             "; a path's orientations are its tangents, each pose facing along it to the next, "
             "not headings to turn to (send a goal for that)");
      return false;
    }
    if (const auto loop =
            biarcLoopProblem(*arcs, positions[a], positions[b], s_.minRadius(p_.d1))) {
      refuse("joining " + at(a) + " to " + at(b) + " (in odom) " + *loop +
             ": send poses that each lie ahead of the one before");
      return false;
    }
    // The first such join names its poses (the strategies' own check of the whole path named
    // only a point of it, and said nothing of a recorded path's noise in its orientations).
    const double kappa =
        std::max(std::abs(arcs->first.curvature), std::abs(arcs->second.curvature));
    if (kappa * s_.minRadius(p_.d1) > 1.0 + 1e-9) {
      refuse("joining " + at(a) + " to " + at(b) + " (in odom) takes an arc of radius " +
             metres(1.0 / kappa) + ", under the radius rule's " + metres(s_.minRadius(p_.d1)) +
             ": the orientations turn tighter than the robot may (a recorded path's noise?); "
             "send the path smoothed, or its positions alone (orientations left the identity) "
             "to have it read as a route");
      return false;
    }
    path.appendSegment(arcs->first);
    path.appendSegment(arcs->second);
  }
  return follow(t, q, v, path, positions[kept->back()]);
}

bool Planner::setPlan(double t, const Configuration& q, const std::vector<Vec2>& given,
                      const Vec2& v) {
  std::string why;
  const std::optional<std::vector<size_t>> kept = distinctPoints(given, &why);
  if (!kept) {
    refuse(why);
    return false;
  }
  std::vector<Vec2> points;
  for (const size_t k : *kept) points.push_back(given[k]);
  points.back() = given.back();  // the goal's pose, not the last cell's
  // A plan from the robot to where it is (a global planner's replan at the goal): arrived.
  if ((points.back() - q.p()).norm() <= s_.xy_tolerance) {
    goal_ = points.back();
    atGoal(false, 0.0, "at the plan's end");
    return true;
  }
  // A point a grid cell, with the grid's noise, thinned to the plan's corners; its start is the
  // robot's cell, the robot itself when that is near (strategy B starts from the robot).
  const double tolerance = s_.point_path_tolerance;
  std::vector<Vec2> corners;
  for (const size_t k : thinPolyline(points, tolerance)) {
    // Thinned, a loop within the tolerance of its start would end where it starts.
    if (corners.empty() || (points[k] - corners.back()).norm() >= kSamePoint) {
      corners.push_back(points[k]);
    }
  }
  if (corners.size() < 2) {
    refuse("the plan lies within point_path_tolerance (" + metres(tolerance) +
           ") of its start, and ends there");
    return false;
  }
  if ((corners.front() - q.p()).norm() <= tolerance && (corners[1] - q.p()).norm() >= kSamePoint) {
    corners.front() = q.p();
  }
  // Just over the smallest radius: an arc at it exactly may round below the strategies' rule.
  const std::optional<Path> path =
      filletedPolyline(corners, tolerance, s_.minRadius(p_.d1) * (1.0 + 1e-9), &why);
  if (!path) {
    refuse("no path along the plan: " + why);
    return false;
  }
  return follow(t, q, v, *path, corners.back());
}

bool Planner::follow(double t, const Configuration& q, const Vec2& v, const Path& path,
                     const Vec2& end) {
  goal_ = end;
  // At the end of a path that starts elsewhere (sent again once driven, say): arrived. (A loop
  // from the robot back to it is driven.)
  if ((goal_ - q.p()).norm() <= s_.xy_tolerance &&
      (path.at(0.0).position - q.p()).norm() > s_.xy_tolerance) {
    atGoal(false, 0.0, "at the path's end");
    return true;
  }
  return start(t, q, v, path, false, 0.0);
}

std::vector<Vec2> Planner::plannedPath() const {
  if (tangent_ && !tangent_->currentPlan().empty()) return tangent_->currentPlan().polyline(0.05);
  if (source_ && !track_.empty()) return track_;  // strategy B: where it will drive
  if (!reference_.empty()) return reference_.polyline(0.05);
  return {};
}

bool Planner::takePlanChanged() {
  const bool c = plan_changed_;
  plan_changed_ = false;
  return c;
}

// The odometry q, `age` [s] old: planner_node's comes with chassis_state at drive_node's
// publish_rate (50 Hz, up to 20 ms old), and meanwhile the chassis has turned on at about the
// rate last commanded (the drive's compensation holds it at gamma_goal from the motion). Strategy
// B puts its velocity at gamma_goal from the chassis heading; from one 12 ms behind, the drive's
// compensation (k = 2) saw the lag as a gamma error and doubled it, and a U-turn to a goal behind
// ended 0.28 m off, 7 cm per 4 ms of lag.
Configuration Planner::turnedOn(const Configuration& q, double age) const {
  Configuration now = q;
  const double dt = std::max(age, 0.0);  // (at most odom_timeout: older fails)
  now.q[kThetaP] += last_.wp * dt;
  now.q[kPhi] += (last_.wp - last_.omega) * dt;  // theta_c = theta_p - phi turns at omega
  return now;
}

Setpoint Planner::next(double t, const Configuration& q, double odom_t, const Vec2& v) {
  Setpoint sp;
  if (status_.state != PlannerStatus::State::kDriving) {
    last_ = sp;
    return sp;
  }
  // A plan that took longer than the odometry's timeout (a long path timed by the dynamics;
  // planner_node plans in its callback) starts its clock at its first period rather than
  // 1.5 s into itself, and the odometry that came meanwhile, still queued behind this period
  // in the node, is judged from the next period on: a path sent while driving failed so.
  const bool late_start = first_period_ && t - t0_ > s_.odom_timeout;
  first_period_ = false;
  if (late_start) {
    t0_ = t;
  } else if (t - odom_t > s_.odom_timeout) {
    fail("odometry stale for " + std::to_string(t - odom_t) + " s: stopped");
    last_ = sp;
    return sp;
  }
  observeRegion(q, v);
  const double tau = t - t0_;
  status_.distance_to_goal = (goal_ - q.p()).norm();
  status_.yaw_error = has_yaw_ ? wrapAngle(goal_yaw_ - q.q[kThetaP]) : 0.0;
  bool moving = false;
  if (source_) {
    status_.path_error = source_->referenceError(tau, q.p());
    moving = tau < source_->duration();
    // (A late start's odometry is from before the plan, while the drive braked.)
    if (moving) sp = source_->next(tau, turnedOn(q, late_start ? 0.0 : t - odom_t), v);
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
      std::string why = "the path ended " + metres(status_.distance_to_goal) +
                        " from the goal (tolerance " + metres(s_.xy_tolerance) + ")";
      if (!track_.empty()) {  // strategy B, whose track is known from the start
        why += ": strategy B drives open loop, and its track (planned_path) ended " +
               metres((track_.back() - goal_).norm()) +
               " from it before the start; strategy A closes on the path";
      }
      fail(why);
    }
  }
  last_ = sp;
  return sp;
}

}  // namespace odd
