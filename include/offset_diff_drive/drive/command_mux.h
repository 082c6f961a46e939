// The drive's two inputs and which one drives (docs: README, "ROS interface"): an operator's
// cmd_vel, in the platform frame, and the planner's setpoint stream. Where both are fresh,
// cmd_vel wins, as an operator overrides the planner in a twist_mux set-up.
#pragma once

#include "offset_diff_drive/angles.h"
#include "offset_diff_drive/kinematics.h"

namespace odd::drive {

/// A task-space command: velocity of p in the world (odom) frame [m/s], platform turn rate
/// theta_p_dot [rad/s], and the turn rate omega of the path [rad/s] that eq. 22 needs.
struct TaskCommand {
  Vec2 v = Vec2::Zero();
  double wp = 0.0;
  double omega = 0.0;
};

enum class Source : int { kNone = 0, kCmdVel = 1, kSetpoint = 2 };
const char* toString(Source s);

struct MuxSettings {
  double cmd_vel_timeout = 0.5;   ///< [s] a cmd_vel older than this no longer drives; 0: never
  double setpoint_timeout = 0.1;  ///< [s] the same for setpoints (the planner streams at 250 Hz)
  /// [s] time constant of the low-pass on the cmd_vel turn-rate estimate; 0: none.
  double omega_filter = 0.1;
  /// [rad] a change of the commanded direction by more than this between two messages is a
  /// step (a joystick flick, a hit, a new command), not a turn: the estimate restarts at zero
  /// instead of taking it for a turn rate (an 84 deg step would read as 15 rad/s for 0.1 s).
  double omega_step = 0.5;
  /// [m/s] below this the commanded direction, and so its turn rate, is undefined.
  double min_speed = 1e-3;
  void validate() const;  ///< config::Error naming the field (NaN fails)
};

class CommandMux {
 public:
  explicit CommandMux(const MuxSettings& s);
  void setSettings(const MuxSettings& s);  ///< keeps the inputs; config::Error on a bad value

  /// An operator's command at time t [s]: (linear.x, linear.y, angular.z) of the platform in its
  /// own frame (base_link) [m/s, m/s, rad/s]. Non-finite input throws std::invalid_argument (the
  /// node drops it before, counting). Its omega is the turn rate of the commanded direction in
  /// odom: angular.z plus the change of the direction in base_link between consecutive
  /// messages, low-passed with omega_filter; a change above omega_step restarts it at zero.
  void setCmdVel(double t, const Vector3& twist_base);

  /// A planner setpoint at time t [s]: velocity [m/s] and platform rate [rad/s] in odom when
  /// in_odom, else in base_link (turned by theta_p when selected), and the path's omega.
  void setSetpoint(double t, const TaskCommand& sp, bool in_odom);

  struct Selected {
    Source source = Source::kNone;
    TaskCommand command;        ///< in odom; zero for kNone
    bool cmd_vel_timed_out = false;   ///< a cmd_vel was received and is now too old
    bool setpoint_timed_out = false;  ///< likewise for setpoints
  };
  /// The command that drives at time t, with the platform heading theta_p [rad] (for inputs
  /// given in base_link).
  Selected select(double t, double theta_p) const;

  double cmdVelOmegaRate() const { return direction_rate_; }  ///< [rad/s], the estimate's part

 private:
  bool fresh(double t, double stamp, double timeout) const;

  MuxSettings s_;
  bool have_cmd_vel_ = false, have_setpoint_ = false;
  double cmd_vel_t_ = 0.0, setpoint_t_ = 0.0;
  Vector3 cmd_vel_ = Vector3::Zero();
  double direction_ = 0.0;       // of the last moving cmd_vel in base_link [rad]
  bool have_direction_ = false;
  double direction_rate_ = 0.0;  // its filtered rate [rad/s]
  TaskCommand setpoint_;
  bool setpoint_in_odom_ = true;
};

}  // namespace odd::drive
