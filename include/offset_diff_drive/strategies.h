// Sources of task-space setpoints, one per command period: a velocity profile and the driving
// strategies of paper section 5 (A: tangent arcs with replanning; B: axle ICR).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "offset_diff_drive/compensation.h"
#include "offset_diff_drive/kinematics.h"
#include "offset_diff_drive/path.h"
#include "offset_diff_drive/path_dynamics.h"
#include "offset_diff_drive/speed_profile.h"

namespace odd {

/// A task-space setpoint for one command period, before compensation.
struct Setpoint {
  Vec2 v = Vec2::Zero();  ///< velocity of p, world frame [m/s]
  double wp = 0.0;        ///< platform turn rate theta_p_dot [rad/s]
  double omega = 0.0;     ///< the path's turn rate [rad/s] (CCW > 0), for gamma_goal (eq. 22)
};

/// Statistics a source reports at the end of a run.
struct SourceStats {
  int replans = 0;                ///< merges planned (strategy A)
  int failed_replans = 0;         ///< replans for which no merge met the radius rule (plan kept)
  double min_planned_radius = 0;  ///< [m] smallest arc radius commanded (+inf for lines)
};

class CommandSource {
 public:
  virtual ~CommandSource() = default;
  /// Time [s] at which the commanded motion ends (may change after a replan).
  virtual double duration() const = 0;
  /// The setpoint for the period [t, t + dt), given the robot's configuration now and the
  /// velocity of p over the last period (zero at the start).
  virtual Setpoint next(double t, const Configuration& c, const Vec2& v_last) = 0;
  /// Distance [m] of p from where the plan meant it to be: from the intended position at t for
  /// a velocity profile, from the reference path for the strategies.
  virtual double referenceError(double t, const Vec2& p) const = 0;
  /// The intended path of p (polyline), for plots.
  virtual std::vector<Vec2> referencePolyline() const = 0;
  virtual SourceStats stats() const { return {}; }
};

/// A world-frame velocity command, piecewise linear in time between breakpoints. Two
/// breakpoints at the same time make a step. The path turn rate is that of the velocity's
/// direction: omega = (v x a) / |v|^2.
class VelocityProfile : public CommandSource {
 public:
  struct Breakpoint {
    double t;   ///< [s]
    Vec2 v;     ///< [m/s]
    double wp;  ///< [rad/s]
  };
  /// Breakpoints with non-decreasing times starting at 0, finite values; else config::Error.
  /// p0: where p starts [m], for the intended trajectory.
  VelocityProfile(std::vector<Breakpoint> points, const Vec2& p0);

  /// Accelerate along direction [rad] for duration/4 to `speed`, hold, decelerate in the last
  /// quarter (the paper's reversal command, section 7.1).
  static VelocityProfile trapezoid(double direction, double speed, double duration,
                                   double ramp_fraction, const Vec2& p0);

  double duration() const override { return points_.back().t; }
  Setpoint next(double t, const Configuration& c, const Vec2& v_last) override;
  double referenceError(double t, const Vec2& p) const override;
  std::vector<Vec2> referencePolyline() const override;

  Setpoint at(double t) const;  ///< the setpoint at time t
  const std::vector<Breakpoint>& breakpoints() const { return points_; }
  Vec2 intendedPosition(double t) const;  ///< exact integral of the velocity from p0 [m]

 private:
  size_t segmentAt(double t) const;
  std::vector<Breakpoint> points_;
  std::vector<Vec2> positions_;  // intended position at each breakpoint
};

/// Limits and timing shared by both strategies.
struct StrategyLimits {
  double v_max = 1.0;          ///< [m/s]
  double a_max = 0.5;          ///< [m/s^2]
  double dt = 0.004;           ///< command period [s]
  double radius_margin = 1.5;  ///< arcs must have radius >= radius_margin * d1 (rule 2)
  /// The robot's dynamic bounds on the speed profile (path_dynamics.h); none: v_max and a_max
  /// alone (a trapezoid).
  std::shared_ptr<const PathDynamics> dynamics;
  void validate() const;  ///< config::Error on non-finite or non-positive values, margin < 1
};

/// Strategy B (Figs. 10, 11): every command is an arc whose centre lies on the wheel-axle line
/// of the chassis at the start of the period, so gamma stays at gamma_goal with no compensation:
/// the velocity of p is c at angle gamma_goal = pi - asin(d1 kappa) from the chassis axis, with
/// kappa the path curvature ramped linearly around each junction of the reference over
/// `ramp_length` [m], or over the shorter of the two segments meeting there where that is
/// shorter (a short piece shortens the ramps at its own ends only). The velocity jumps where the
/// curvature changes; the position error grows with tighter turns because the direction of motion
/// follows the chassis, not the reference. Pushing, the same holds with gamma_goal's mirror asin(d1
/// kappa). With limits.dynamics the speed profile is bounded by the dynamics along the driven
/// track, from the chassis and platform headings of the first setpoint's configuration. The profile
/// starts from v0 [m/s] (a plan made while the robot drives: its speed along the drive direction).
class AxleIcrStrategy : public CommandSource {
 public:
  /// Throws config::Error when the reference breaks the radius rule or a value is invalid (v0
  /// negative or not finite).
  AxleIcrStrategy(double d1, Path reference, double ramp_length, const StrategyLimits& limits,
                  Drive drive = Drive::kPull, double v0 = 0.0);

  double duration() const override { return profile_->duration(); }
  Setpoint next(double t, const Configuration& c, const Vec2& v_last) override;
  double referenceError(double t, const Vec2& p) const override;
  std::vector<Vec2> referencePolyline() const override { return reference_.polyline(0.05); }
  SourceStats stats() const override;

  /// The commanded curvature [1/m] at arc length s [m] (with the ramps).
  double curvature(double s) const;
  const SpeedProfile& profile() const { return *profile_; }
  const Path& reference() const { return reference_; }
  /// The track p follows when the robot follows the commands exactly from p0 [m] with the
  /// chassis heading theta_c0 [rad]: the chassis turns with the commanded curvature kappa(s)
  /// and p moves at gamma_goal(kappa(s)) from it, so the track leaves the reference wherever
  /// kappa is not that of a pure pull (push) line, by up to asin(d1 kappa) in direction. Points
  /// every `step` [m] of arc length (midpoint rule) and the end.
  std::vector<Vec2> drivenTrack(const Vec2& p0, double theta_c0, double step) const;

 private:
  double d1_;
  Path reference_;
  std::vector<double> ramps_;  // [m] each junction's ramp, by its second segment's index
  StrategyLimits limits_;
  Drive drive_;
  double v0_;
  std::shared_ptr<const SpeedProfile> profile_;
  bool profiled_ = false;  // the dynamic profile made (at the first setpoint)
};

/// Strategy A (rules 1 and 2 of section 5): the robot follows a G1 chain of arcs and lines. The
/// first plan starts tangent to the chassis' pure pull direction (pure push when pushing); every
/// `replan_period` [s] a biarc from the robot's actual position, tangent to its actual direction of
/// motion, merges back into the reference `lookahead` [m] ahead of the closest point (doubled, up
/// to 5 times, until both arcs keep radius >= radius_margin * d1). The chain is time-parameterised
/// with a trapezoidal profile under v_max and a_max, starting from the speed being commanded (with
/// limits.dynamics, bounded by the dynamics too, the platform at its heading when planned); the
/// first plan from v0 [m/s] (a plan made while the robot drives: its speed along the drive
/// direction).
class TangentArcStrategy : public CommandSource {
 public:
  /// Throws config::Error for an invalid value (v0 negative or not finite).
  TangentArcStrategy(double d1, Path reference, const StrategyLimits& limits, double replan_period,
                     double lookahead, Drive drive = Drive::kPull, double v0 = 0.0);

  double duration() const override;
  Setpoint next(double t, const Configuration& c, const Vec2& v_last) override;
  double referenceError(double t, const Vec2& p) const override;
  std::vector<Vec2> referencePolyline() const override { return reference_.polyline(0.05); }
  SourceStats stats() const override { return stats_; }

  /// Plans from a pose: position [m], heading of motion [rad], current speed [m/s] at time t
  /// (the platform's heading that of the last setpoint's configuration, 0 before any).
  /// Returns false (and keeps the current plan) if no merge meets the radius rule.
  bool plan(double t, const Vec2& position, double heading, double speed);
  const Path& currentPlan() const { return plan_; }
  /// The current plan sampled every dt from its start, open loop.
  std::vector<Setpoint> plannedStream() const;
  const SpeedProfile& profile() const { return *profile_; }  ///< the current plan's (planned)

 private:
  Setpoint sample(double tau) const;

  double d1_;
  Path reference_;
  StrategyLimits limits_;
  double replan_period_, lookahead_;
  Drive drive_;
  double v0_;
  Path plan_;
  std::shared_ptr<const SpeedProfile> profile_;
  double theta_p_ = 0.0;      // the platform's heading [rad], for the dynamic profile
  double t_plan_ = 0.0;       // start time of the current plan [s]
  double next_replan_ = 0.0;  // [s]
  double last_speed_ = 0.0;
  bool planned_ = false;
  SourceStats stats_;
};

}  // namespace odd
