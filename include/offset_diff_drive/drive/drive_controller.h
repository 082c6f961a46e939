// drive_node's logic, one call per 4 ms period (docs/design.md#processes-and-data-flow): the
// command that drives (CommandMux), compensation (eq. 25) on the measured chassis heading, the
// speed limits by one factor (limitTwist), the acceleration limit that keeps the direction, the
// inverse kinematics, and the odometry it all relies on. ROS-free: drive_node feeds it and
// publishes what it says.
#pragma once

#include <limits>
#include <optional>

#include "offset_diff_drive/compensation.h"
#include "offset_diff_drive/drive/axis_limiter.h"
#include "offset_diff_drive/drive/command_mux.h"
#include "offset_diff_drive/drive/dynamic_limiter.h"
#include "offset_diff_drive/drive/odometry.h"

namespace odd::drive {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// Limits of the body twist in base_link, beside the axes' own (diff_drive_controller's linear
/// x and angular z, and the lateral speed an omnidirectional base has). Infinite: none.
struct BodyLimits {
  double forward_speed = kInfinity;   ///< [m/s] of linear.x > 0
  double backward_speed = kInfinity;  ///< [m/s] of linear.x < 0, its magnitude
  double lateral_speed = kInfinity;   ///< [m/s] of |linear.y|
  double turn_rate = kInfinity;       ///< [rad/s] of |angular.z|
  double accel = kInfinity;           ///< [m/s^2] of linear.x and of linear.y
  double angular_accel = kInfinity;   ///< [rad/s^2] of angular.z
  double jerk = kInfinity;            ///< [m/s^3] of linear.x and of linear.y
  double angular_jerk = kInfinity;    ///< [rad/s^3] of angular.z
  void validate() const;              ///< config::Error naming the field: each > 0 (NaN fails)
};

/// The factor in (0, 1] that brings a twist within the body's speed limits: (vx, vy) in
/// base_link [m/s] and angular.z [rad/s].
double bodySpeedFactor(const BodyLimits& b, const Vector3& twist_base);

struct DriveSettings {
  MuxSettings mux;
  CompensationSettings compensation;
  /// Speed limits [rad/s] of the wheels and the platform joint (those of the parameter set
  /// unless lowered; raising them above it is refused).
  double wheel_speed_max = 0.0, platform_speed_max = 0.0;
  Vector3 accel_max{20.0, 20.0, 10.0};  ///< [rad/s^2] left, right, platform
  Vector3 jerk_max = Vector3::Constant(kInfinity);  ///< [rad/s^3] left, right, platform
  BodyLimits body;
  DynamicBounds dynamics;               ///< torque, traction and tip-over (off by default)
  /// [s] the dynamic limiter's look-ahead while the kinematic limits hold the axes back
  /// (limitDynamics' lookahead), [0, 1]; 0: none
  double lookahead = 0.04;
  /// The dynamic limiter also holds each step to the PLC's loops' response, from the feedback's
  /// torques (setDriveFeedback; limitDynamics' feedback). Off by default: see
  /// dynamic_loop_response.
  bool loop_response = false;
  double period = 0.004;                ///< [s] nominal command period
  OdometrySettings odometry;
  /// Checks every value against the parameter set; config::Error naming the field and value.
  void validate(const RobotParams& p) const;
  /// The defaults for a parameter set: its speed limits, compensation on in a band of
  /// +-25 deg around pure pull with 10 deg of hysteresis (why not the whole pull region:
  /// docs/design.md#compensation-and-strategies). drive_node's schema has the same
  /// (tests/test_settings.cpp).
  static DriveSettings defaults(const RobotParams& p);
};

/// What one period decided, for the LCM command and the ChassisState message.
struct DriveStep {
  double t = 0.0;                   ///< [s]
  Source source = Source::kNone;    ///< which input drove
  TaskCommand input;                ///< the selected command (odom frame), before compensation
  Compensated comp{};               ///< eq. 25's result (gamma of input and output, goal, error)
  Vector3 twist_out = Vector3::Zero();  ///< after compensation and limits: (vx, vy) odom, wp
  double speed_scale = 1.0;         ///< of the speed limits, the body's and the axes' (1: none)
  AccelLimited accel;               ///< of the acceleration and jerk limits
  /// Of the dynamic limiter: its scale and bound when it is on; the predicted demand of the
  /// command either way.
  DynamicLimited dynamics;
  Bound acting = Bound::kNone;      ///< the limit that decided the command (kNone: none)
  Vector3 axis_rates = Vector3::Zero();  ///< commanded: left, right, platform [rad/s]
  bool enable = false;              ///< FLAG_ENABLE
  bool reset = false;               ///< FLAG_RESET (once per request)
  bool cmd_vel_timed_out = false, setpoint_timed_out = false;
  /// The dynamic limiter's share of the factor: the commanded rates' projection on the
  /// kinematic limiter's (1 when it did not act).
  double dynamic_factor = 1.0;
  /// All limits' factor: < 1 when they hold the command back, > 1 while braking down to it.
  double limitScale() const { return speed_scale * accel.scale * dynamic_factor; }
  bool limited() const { return acting != Bound::kNone; }
};

class DriveController {
 public:
  /// Throws config::Error for bad parameters or settings.
  DriveController(const RobotParams& p, const DriveSettings& s);

  CommandMux& mux() { return mux_; }
  Odometry& odometry() { return odometry_; }
  const Odometry& odometry() const { return odometry_; }

  /// New settings (dynamic_reconfigure) without losing the inputs, the odometry or the last
  /// command; a bad value throws config::Error and changes nothing.
  void reconfigure(const DriveSettings& s);
  const DriveSettings& settings() const { return s_; }

  void setEnabled(bool on) { enabled_ = on; }
  bool enabled() const { return enabled_; }
  /// The next step's command carries FLAG_RESET once.
  void requestReset() { reset_pending_ = true; }

  /// A payload on the platform from now on: mass [kg], centre of mass (x, y) in the platform
  /// frame and height above the floor [m]; the dynamic limits and the reported margins follow at
  /// once. Throws config::Error naming the value (and changes nothing) if the parameter set
  /// refuses it.
  void setPayload(double mass, double x, double y, double height);
  const RobotParams& params() const { return p_; }

  /// The PLC's latest measured torques [N m] (its velocity loops' output), for the dynamic
  /// limiter's prediction of what the loops do with the next step. Torques all zero (a PLC that
  /// does not measure them, plc_emulator) or not finite clear it: the loops' response is then
  /// not predicted.
  void setDriveFeedback(const Vector3& torque);

  /// One period at time t [s]. Non-finite intermediate values throw std::runtime_error (never
  /// sent).
  DriveStep step(double t);
  const DriveStep& last() const { return last_; }

 private:
  void setParams(const RobotParams& p);  // p_, and limited_ from it with the speed limits
  RobotParams p_;
  RobotParams limited_;  // p_ with the settings' speed limits
  DriveSettings s_;
  CommandMux mux_;
  Odometry odometry_;
  bool enabled_ = false;
  bool reset_pending_ = false;
  bool stepped_ = false;
  DriveStep last_;
  Vector3 accel_ = Vector3::Zero();  // the axes' acceleration of the last period [rad/s^2]
  std::optional<DriveFeedback> feedback_;  // the PLC's measured torques, when it measures them
};

}  // namespace odd::drive
