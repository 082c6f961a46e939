// The parameters of planner_node, markers_node and physics_node (their private namespaces;
// config/planner.yaml, config/drive.yaml for markers_node, config/physics.yaml), one schema
// each: every key's type, unit, range and default. ROS-free, as settings/drive_node.h.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "offset_diff_drive/config/schema.h"
#include "offset_diff_drive/markers.h"
#include "offset_diff_drive/physics/plc_standin.h"
#include "offset_diff_drive/physics_settings.h"
#include "offset_diff_drive/planner.h"
#include "offset_diff_drive/scenario.h"
#include "offset_diff_drive/settings/drive_node.h"

namespace odd::settings {

struct PlannerNode {
  std::string params_file;
  std::string strategy = "A";  ///< A: tangent arcs with replanning; B: axle ICR
  std::string drive = "pull";  ///< pull (the paper's case) or push
  double v_max = 0.3, a_max = 0.3;  ///< [m/s], [m/s^2]
  double period = 0.004;            ///< [s] one setpoint per bridge period
  double radius_margin = 1.5;       ///< arcs not tighter than this x d1 (rule 2)
  double replan_period = 0.5;       ///< [s] strategy A
  double lookahead = 1.0;           ///< [m] strategy A's merge distance, B's join ahead
  double ramp_length = 0.3;         ///< [m] strategy B's curvature ramps
  double xy_tolerance = 0.1;        ///< [m]
  double point_path_tolerance = 0.05;  ///< [m] a global planner's plan followed within this
  double yaw_tolerance = 0.1;       ///< [rad]
  double platform_rate_max = 0.5;   ///< [rad/s]
  double odom_timeout = 0.25;       ///< [s]
  double gamma_offset_max_deg = 15.0;  ///< [deg] the plans' largest gamma_goal offset
  double feedback_rate = 10.0;      ///< [Hz] of the move_base action's feedback
  std::string odom_frame = "odom";
  DynamicBounds dynamics;  ///< dynamic_*: the plans' speed profiles bounded by the dynamics
};
const config::Schema<PlannerNode>& plannerNodeSchema();
/// The planner's settings; config::Error naming the key for a value the robot cannot reach
/// (v_max above its wheels' limit, platform_rate_max above the joint's).
PlannerSettings plannerSettings(const PlannerNode& n, const RobotParams& robot);

/// markers_node reads drive_node's parameters (the launch files load config/drive.yaml into
/// both, for the compensation bands and the frames) and its own.
struct MarkersNode {
  DriveNode drive;
  viz::MarkerSettings markers;
  bool odom_tf = false;  ///< turn odom into odom -> base_link (replay.launch)
};
const config::Schema<MarkersNode>& markersNodeSchema();
/// The table of markers_node's own keys (those it does not share with drive_node).
std::string markersOwnParameters();

struct PhysicsNode {
  std::string params_file;
  PhysicsSettings physics;
  physics::StandinSettings standin;
  std::array<double, 3> initial_pose{0.0, 0.0, 0.0};  ///< x, y [m], theta_p [rad] in world
  std::optional<double> initial_chassis_yaw;          ///< [rad]; none: initial_pose's heading
  double initial_caster_deg = -90.0;                  ///< [deg]
  std::string address = "127.0.0.1";  ///< the PLC's socket
  int port = 30001;
  std::string bridge_address;  ///< empty: commands from anywhere
  int bridge_port = 0;         ///< 0: from any port
  double max_lag = 0.02;       ///< [s] behind the wall clock before steps are skipped
  int realtime_priority = 0;   ///< SCHED_FIFO of the simulation thread; 0: none
  double publish_rate = 50.0;  ///< [Hz]
  double diagnostic_period = 1.0;  ///< [s] of /diagnostics (diagnostic_updater reads it itself)
  bool publish_tf = true;
  std::string world_frame = "world", base_frame = "ground_truth/base_link";
  std::string odom_frame = "odom";  ///< a static world -> odom at the start pose; "": none
  /// The start: the robot at rest in initial_pose with its chassis and caster.
  Configuration start() const;
};
const config::Schema<PhysicsNode>& physicsNodeSchema();

/// The nodes' parameters that start the stack as the scenario starts, so that a closed-loop run
/// and the scenario runner's run of one file are on the same terms: physics_node's initial_pose,
/// initial_chassis_yaw (the chassis alignment resolved against the path) and
/// initial_caster_deg; drive_node's compensation (enabled, gain, min_speed, hysteresis, bands)
/// and the caster angle it assumes; for a path, planner_node's strategy (A for tangent_arcs, B
/// for axle_icr), v_max, a_max, period, radius_margin, its replanning or ramps and
/// dynamic_limits (the scenario's dynamic_profile). A map {physics_node: {...}, drive_node:
/// {...}[, planner_node: {...}]} that each node's schema applies (`oddrive nodes SCENARIO`); the
/// rest of each node's parameters are its
/// own files'. The floor (the scenario's `physics:`) is physics_node's config/physics.yaml. With a
/// payload, also `parameter_set`: every key of p (the scenario's robot, sc.robot()), the
/// parameter set both nodes then load instead of the file's.
YAML::Node scenarioNodeParameters(const Scenario& sc, const RobotParams& p);

}  // namespace odd::settings
