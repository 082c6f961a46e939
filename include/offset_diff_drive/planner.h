// planner_node's logic: from a goal pose (RViz's 2D Nav Goal) or a reference path to a stream of
// task-space setpoints with strategy A (tangent arcs, replanned on the odometry) or B (axle
// ICR), the platform turned towards the goal's orientation on the way, and a status that says
// why when it fails. A goal is reached in the configured drive direction from any start: the
// reference leaves along the chassis' drive direction, turns no tighter than keeps gamma_goal
// within gamma_offset_max of pure pull, and runs straight to the goal
// (docs/ros.md#how-planner_node-reaches-a-goal). ROS-free; the node feeds it odometry and
// publishes its setpoints.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "offset_diff_drive/strategies.h"

namespace odd {

struct PlannerSettings {
  enum class Strategy { kA, kB };
  Strategy strategy = Strategy::kA;
  Drive drive = Drive::kPull;  ///< the paper's case
  StrategyLimits limits;       ///< v_max, a_max, the 4 ms period, the radius rule's margin
  double replan_period = 0.5;  ///< [s] strategy A
  double lookahead = 1.0;      ///< [m] strategy A's merge distance; B's join ahead (setPath)
  double ramp_length = 0.3;    ///< [m] strategy B's curvature ramps
  double xy_tolerance = 0.1;   ///< [m] arrived within this of the goal
  /// [m] how far a plan given without tangents (setPlan) may be left: thinned to its corners
  /// within this, which are rounded by arcs passing within this of them where the radius rule
  /// allows.
  double point_path_tolerance = 0.05;
  double yaw_tolerance = 0.1;  ///< [rad] and with the platform within this of its heading
  double platform_rate_max = 0.5;  ///< [rad/s] turning the platform towards the goal's heading
  double odom_timeout = 0.25;      ///< [s] older odometry stops the robot
  /// [rad] in (0, pi/2): the largest offset of gamma_goal from pure pull (or push) a plan asks
  /// for; arcs are no tighter than d1 / sin(gamma_offset_max). Below drive_node's compensation
  /// band, with margin, so that a turn keeps the chassis inside it.
  double gamma_offset_max = 0.2617993877991494;  // 15 deg
  /// [m/s] moving slower than this, a sample does not count for the drive fraction.
  double moving_speed = 0.02;
  /// Enabled: the speed profiles keep these bounds of the robot's dynamics too, with the
  /// payload the drive assumes (followPayload; path_dynamics.h), so that drive_node's limiter
  /// rarely acts.
  DynamicBounds dynamics;
  void validate() const;  ///< config::Error naming the field
  /// The smallest arc radius [m] a plan uses for a robot with this d1 [m]: the radius rule's
  /// radius_margin d1, or d1 / sin(gamma_offset_max) if larger.
  double minRadius(double d1) const;
};

const char* toString(PlannerSettings::Strategy s);

struct PlannerStatus {
  enum class State { kIdle = 0, kDriving = 1, kArrived = 2, kFailed = 3, kCancelled = 4 };
  State state = State::kIdle;
  std::string reason = "no goal yet";
  double distance_to_goal = 0;  ///< [m]
  double path_error = 0;        ///< [m] from the reference
  double yaw_error = 0;         ///< [rad]
  int replans = 0;
  /// Of the samples moving faster than moving_speed since the goal, the fraction whose gamma
  /// lay in the drive direction's region (pull: cos gamma < 0); 1 before any moved.
  double drive_fraction = 1.0;
  /// How often the chassis left the drive direction's region while moving, since the goal.
  int drive_exits = 0;
  bool in_drive_region = true;  ///< at the last moving sample
};

const char* toString(PlannerStatus::State s);

/// A pose in odom: x, y [m], yaw [rad].
using Pose2 = std::array<double, 3>;

/// A nav_msgs/Path's poses as planner_node reads them (`headings` of the orientations as sent,
/// their yaw in odom): each pose's heading is the path's tangent there, into `tangents`. A plan
/// of three poses or more whose poses but the last carry no heading (the identity or a zero
/// quaternion: navfn's and global_planner's plans) or the route's heading (global_planner's
/// default orientation_mode, forward: the first pose facing the one a window on, each other the
/// chord across its window) has none: `tangents` is left empty, and
/// the last pose's heading (the goal's, where the robot would face) is not used. Returns why
/// for a pose the planner refuses: its orientation not finite or tilted, or a zero quaternion
/// in a path with tangents.
std::optional<std::string> readPathPoses(const std::vector<Vec2>& positions,
                                         const std::vector<PlanarHeading>& headings,
                                         std::vector<double>* tangents);

class Planner {
 public:
  /// Throws config::Error for bad settings.
  Planner(const RobotParams& p, const PlannerSettings& s);

  /// Drives to a goal from the robot's configuration q (odometry) at time t [s]: a straight
  /// reference from the platform axis to the goal; strategy A merges into it from the chassis'
  /// pull direction, strategy B follows a biarc from that direction. A new goal preempts the
  /// last. Returns false (status failed, with why) when no path meets the radius rule. The
  /// plan starts from the speed of the platform axis' velocity v [m/s] (odometry, odom frame)
  /// along the drive direction, at most v_max: a goal or path sent while driving goes on
  /// without braking first.
  bool setGoal(double t, const Configuration& q, const Pose2& goal, const Vec2& v = Vec2::Zero());
  /// Follows a reference path given as poses (position and tangent heading) in odom, the
  /// platform's heading held; G1 between the poses by biarcs, a pose within 1 cm of the one
  /// kept before it left out. Returns false (failed, naming both poses by their index in
  /// `poses`) where no biarc joins two poses or it is a loop longer than three times their
  /// distance and a circle of minRadius (a pose behind the one before it, facing nearly its
  /// way). v as for setGoal.
  bool setPath(double t, const Configuration& q, const std::vector<Pose2>& poses,
               const Vec2& v = Vec2::Zero());
  /// Follows a plan given as points without tangents (a global planner's, a point a grid cell)
  /// in odom: thinned to its corners within point_path_tolerance (thinPolyline), its first
  /// point taken as the robot's position when within that of it, and its corners rounded by
  /// arcs within point_path_tolerance of them but no tighter than minRadius
  /// (filletedPolyline). A plan ending within xy_tolerance of the robot has arrived. v as for
  /// setGoal.
  bool setPlan(double t, const Configuration& q, const std::vector<Vec2>& points,
               const Vec2& v = Vec2::Zero());
  /// The payload the drive assumes (drive_node's ~set_payload, as chassis_state carries it):
  /// mass [kg], x, y [m] in the platform frame, height [m]. The next goal or path is planned
  /// with it (with `dynamics` enabled, its speed profile); the plan being driven keeps its own.
  /// Returns false when it is the one planned with already; config::Error for one the parameter
  /// set's checks refuse (the planner's robot unchanged).
  bool followPayload(double mass, double x, double y, double height);
  const RobotParams& robot() const { return p_; }
  /// Stops (zero setpoints) with this reason; the status says failed.
  void abort(const std::string& why);
  /// A goal or path refused (the planner's own refusals, and those before it saw one: no
  /// transform, no odometry): stops; the status says failed, this reason, and none of the
  /// figures of the goal before it (distance, errors, replans, drive fraction).
  void refuse(const std::string& why);
  /// Stops a goal being driven (zero setpoints: drive_node brakes at its limits); the status
  /// says cancelled. False when nothing was being driven.
  bool cancel(const std::string& why = "cancelled: braking to a stop");

  /// The setpoint for the period [t, t + dt) from the odometry q that arrived at odom_t [s] and
  /// the platform axis' velocity v [m/s]. Zero when idle, arrived or failed; fails when the
  /// odometry is older than odom_timeout. A plan whose first period comes more than
  /// odom_timeout after its request (planning took that long) starts its clock at that period,
  /// and its odometry is judged from the next one on. The strategies get the chassis heading
  /// as it is at t: q's, turned on at the chassis rate last commanded for the odometry's age.
  Setpoint next(double t, const Configuration& q, double odom_t, const Vec2& v);

  const PlannerStatus& status() const { return status_; }
  /// The path being followed (strategy A's current plan; B's reference), for planned_path.
  std::vector<Vec2> plannedPath() const;
  /// True once after the planned path changed (a new goal, a replan).
  bool takePlanChanged();

 private:
  // A reference path ending at `end`: arrived if the robot is there already (and the path
  // starts elsewhere), else started.
  bool follow(double t, const Configuration& q, const Vec2& v, const Path& path, const Vec2& end);
  bool start(double t, const Configuration& q, const Vec2& v, Path reference, bool has_yaw,
             double yaw);
  // Already at the goal (goal_): nothing to drive but the platform's turn to yaw, if it has one.
  void atGoal(bool has_yaw, double yaw, const std::string& reason);
  void fail(const std::string& why);
  Configuration turnedOn(const Configuration& q, double age) const;
  void startStatus(const std::string& reason);  // driving, counts reset
  void observeRegion(const Configuration& q, const Vec2& v);
  void useRobot(const RobotParams& p);  // p_, and the dynamics the strategies are given

  RobotParams p_;
  PlannerSettings s_;
  std::unique_ptr<CommandSource> source_;
  TangentArcStrategy* tangent_ = nullptr;  // source_ when strategy A
  Path reference_;
  std::vector<Vec2> track_;  // strategy B's driven track, for plannedPath
  Vec2 goal_ = Vec2::Zero();
  bool has_yaw_ = false;
  double goal_yaw_ = 0;
  double t0_ = 0;
  bool first_period_ = false;  // the plan has not had a period yet
  int last_replans_ = 0;
  Setpoint last_;  // the setpoint of the last period
  bool plan_changed_ = false;
  int moving_samples_ = 0, drive_samples_ = 0;  // since the goal, for drive_fraction
  PlannerStatus status_;
};

}  // namespace odd
