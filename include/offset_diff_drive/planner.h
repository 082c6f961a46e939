// planner_node's logic: from a goal pose (RViz's 2D Nav Goal) or a reference path to a stream of
// task-space setpoints with strategy A (tangent arcs, replanned on the odometry) or B (axle
// ICR), the platform turned towards the goal's orientation on the way, and a status that says
// why when it fails. ROS-free; the node feeds it odometry and publishes its setpoints.
#pragma once

#include <array>
#include <memory>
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
  double lookahead = 1.0;      ///< [m] strategy A's merge distance
  double ramp_length = 0.3;    ///< [m] strategy B's curvature ramps
  double xy_tolerance = 0.1;   ///< [m] arrived within this of the goal
  double yaw_tolerance = 0.1;  ///< [rad] and with the platform within this of its heading
  double platform_rate_max = 0.5;  ///< [rad/s] turning the platform towards the goal's heading
  double odom_timeout = 0.25;      ///< [s] older odometry stops the robot
  void validate() const;           ///< ConfigError naming the field
};

const char* toString(PlannerSettings::Strategy s);

struct PlannerStatus {
  enum class State { kIdle = 0, kDriving = 1, kArrived = 2, kFailed = 3 };
  State state = State::kIdle;
  std::string reason = "no goal yet";
  double distance_to_goal = 0;  ///< [m]
  double path_error = 0;        ///< [m] from the reference
  double yaw_error = 0;         ///< [rad]
  int replans = 0;
};

/// A pose in odom: x, y [m], yaw [rad].
using Pose2 = std::array<double, 3>;

class Planner {
 public:
  /// Throws ConfigError for bad settings.
  Planner(const RobotParams& p, const PlannerSettings& s);

  /// Drives to a goal from the robot's configuration q (odometry) at time t [s]: a straight
  /// reference from the platform axis to the goal; strategy A merges into it from the chassis'
  /// pull direction, strategy B follows a biarc from that direction. A new goal preempts the
  /// last. Returns false (status failed, with why) when no path meets the radius rule.
  bool setGoal(double t, const Configuration& q, const Pose2& goal);
  /// Follows a reference path given as poses (position and tangent heading) in odom, the
  /// platform's heading held; G1 between the poses by biarcs.
  bool setPath(double t, const Configuration& q, const std::vector<Pose2>& poses);
  /// Stops (zero setpoints) with this reason; the status says failed.
  void abort(const std::string& why);

  /// The setpoint for the period [t, t + dt) from the odometry q that arrived at odom_t [s] and
  /// the platform axis' velocity v [m/s]. Zero when idle, arrived or failed.
  Setpoint next(double t, const Configuration& q, double odom_t, const Vec2& v);

  const PlannerStatus& status() const { return status_; }
  /// The path being followed (strategy A's current plan; B's reference), for planned_path.
  std::vector<Vec2> plannedPath() const;
  /// True once after the planned path changed (a new goal, a replan).
  bool takePlanChanged();

 private:
  bool start(double t, const Configuration& q, Path reference, bool has_yaw, double yaw);
  void fail(const std::string& why);

  RobotParams p_;
  PlannerSettings s_;
  std::unique_ptr<CommandSource> source_;
  TangentArcStrategy* tangent_ = nullptr;  // source_ when strategy A
  Path reference_;
  Vec2 goal_ = Vec2::Zero();
  bool has_yaw_ = false;
  double goal_yaw_ = 0;
  double t0_ = 0;
  int last_replans_ = 0;
  bool plan_changed_ = false;
  PlannerStatus status_;
};

}  // namespace odd
