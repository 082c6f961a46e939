// drive_node's parameters (its private namespace; config/drive.yaml), one schema for the
// parameter server and dynamic_reconfigure alike: every key's type, unit, range and default.
// ROS-free: the node converts its parameters into the tree the schema reads.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "offset_diff_drive/compensation.h"
#include "offset_diff_drive/config/schema.h"
#include "offset_diff_drive/drive/drive_controller.h"
#include "offset_diff_drive/settings_schema.h"

namespace odd::settings {

struct DriveNode {
  std::string params_file;  ///< the robot's parameter set (required; the launch files set it)
  double period = 0.004;            ///< [s] nominal command period, the bridge's
  double cmd_vel_timeout = 0.5;     ///< [s] older cmd_vel brakes to zero; 0: never
  double setpoint_timeout = 0.1;    ///< [s] older setpoints brake to zero
  double omega_filter = 0.1;        ///< [s] time constant of the cmd_vel turn-rate estimate
  double omega_step = 0.5;          ///< [rad] a larger change of direction is a step
  bool compensation_enabled = true;
  double compensation_gain = 2.0;   ///< k of eq. 25
  double compensation_min_speed = 1e-3;  ///< [m/s]
  double compensation_hysteresis_deg = 10.0;  ///< [deg]
  std::vector<CompensationBand> compensation_bands = defaultCompensationBands();
  std::optional<double> wheel_speed_max, platform_speed_max;  ///< [rad/s]; none: the set's
  double wheel_accel_max = 20.0;     ///< [rad/s^2]
  double platform_accel_max = 10.0;  ///< [rad/s^2]
  std::optional<double> wheel_jerk_max, platform_jerk_max;  ///< [rad/s^3]; none: no limit
  /// The body twist's limits in base_link; none: no limit (the axes' limits still hold).
  std::optional<double> body_forward_speed_max, body_backward_speed_max;  ///< [m/s] linear.x
  std::optional<double> body_lateral_speed_max;                           ///< [m/s] linear.y
  std::optional<double> body_turn_rate_max;                               ///< [rad/s]
  std::optional<double> body_accel_max, body_angular_accel_max;  ///< [m/s^2], [rad/s^2]
  std::optional<double> body_jerk_max, body_angular_jerk_max;    ///< [m/s^3], [rad/s^3]
  DynamicBounds dynamics;             ///< dynamic_*: the dynamic limiter (drive/dynamic_limiter.h)
  double dynamic_lookahead = drive::DriveSettings().lookahead;  ///< [s] its look-ahead
  bool dynamic_loop_response = drive::DriveSettings().loop_response;  ///< the PLC's loops' too
  double encoder_spike_factor = 3.0;  ///< a sample faster than this x the speed limit: a spike
  double initial_caster_deg = -90.0;  ///< [deg] the caster's assumed angle until measured
  int velocity_rolling_window_size = 10;  ///< feedback intervals the odometry's twist averages
  bool open_loop = false;                 ///< odometry from the command, not the encoders
  double wheel_radius_multiplier = 1.0;       ///< the odometry's R is the set's times this
  double wheel_separation_multiplier = 1.0;   ///< and its d2
  bool publish_cmd = false;  ///< the limited, compensated command on cmd_vel_out
  bool allow_multiple_cmd_vel_publishers = true;  ///< false: brake while two or more publish
  bool start_enabled = false;
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  std::string channel_command = "ODD_AXIS_COMMAND", channel_feedback = "ODD_AXIS_FEEDBACK",
              channel_status = "ODD_BRIDGE_STATUS";
  double publish_rate = 50.0;  ///< [Hz] odom, tf, joint_states, chassis_state
  double diagnostic_period = 1.0;  ///< [s] of /diagnostics (diagnostic_updater reads it itself)
  bool enable_odom_tf = true;
  std::string odom_frame = "odom", base_frame = "base_link";
  std::array<double, 6> pose_covariance_diagonal{1e-3, 1e-3, 1e6, 1e6, 1e6, 1e-3};
  std::array<double, 6> twist_covariance_diagonal{1e-3, 1e-3, 1e6, 1e6, 1e6, 1e-3};
};

const config::Schema<DriveNode>& driveNodeSchema();

/// The DriveController's settings for the robot: the set's speed limits where none are given.
/// Throws config::Error naming the key for a value the parameter set forbids (a speed above its
/// limit).
drive::DriveSettings driveSettings(const DriveNode& n, const RobotParams& robot);

/// The dynamic bounds' keys (dynamic_limits, dynamic_torque_fraction, dynamic_traction_use_max,
/// dynamic_margin_min), for drive_node's limiter and planner_node's profiles alike.
const config::Schema<DynamicBounds>& dynamicBoundsSchema();

/// The keys dynamic_reconfigure may change (cfg/Drive.cfg has exactly these, with the schema's
/// ranges and defaults: tests/test_settings.cpp checks it).
const std::vector<std::string>& driveReconfigurableKeys();

}  // namespace odd::settings
