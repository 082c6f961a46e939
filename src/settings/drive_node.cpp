#include "offset_diff_drive/settings/drive_node.h"

#include "offset_diff_drive/kinematics.h"
#include "offset_diff_drive/link/lcm_udpm.h"

namespace odd::settings {

namespace rules = config::rules;

const config::Schema<DynamicBounds>& dynamicBoundsSchema() {
  static const config::Schema<DynamicBounds> schema = [] {
    using B = DynamicBounds;
    config::Schema<B> s("dynamic bounds");
    s.boolean("dynamic_limits", &B::enabled)
        .doc("keep the bounds below: drive_node scales the command's step so that the predicted "
             "torques, traction and tip-over margins keep them and slows down where the speed "
             "alone crosses them (docs/model.md#the-dynamic-limiter); planner_node times its "
             "plans within them (docs/model.md#the-planners-speed-profile)");
    s.number("dynamic_torque_fraction", &B::torque_fraction).range(0.0, 1.0).openLow()
        .doc("of the parameter set's wheel_torque_max and platform_torque_max");
    s.number("dynamic_traction_use_max", &B::traction_use).range(0.0, 1.0).openLow()
        .doc("each contact's friction force over mu times its normal load");
    s.number("dynamic_margin_min", &B::margin).unit("m").range(0.0, 0.5)
        .doc("the dynamic tip-over margin kept (less only where the robot has less at rest)");
    return s;
  }();
  return schema;
}

const config::Schema<DriveNode>& driveNodeSchema() {
  static const config::Schema<DriveNode> schema = [] {
    using D = DriveNode;
    config::Schema<D> s("drive_node");
    s.text("params_file", &D::params_file).required()
        .doc("the robot's parameter set (config/params/*.yaml)");
    s.number("period", &D::period).unit("s").range(1e-4, 0.1)
        .doc("the command period, as the bridge's");
    s.number("cmd_vel_timeout", &D::cmd_vel_timeout).unit("s").range(0.0, 3600.0)
        .doc("older cmd_vel brakes to zero; 0: never");
    s.number("setpoint_timeout", &D::setpoint_timeout).unit("s").range(0.0, 3600.0)
        .doc("older planner setpoints brake to zero; 0: never");
    s.number("omega_filter", &D::omega_filter).unit("s").range(0.0, 10.0)
        .doc("time constant of the cmd_vel turn-rate estimate; 0: none");
    s.number("omega_step", &D::omega_step).unit("rad").range(1e-3, 3.1416)
        .doc("a larger change of direction between two cmd_vel is a step, not a turn");
    s.boolean("compensation_enabled", &D::compensation_enabled)
        .doc("eq. 25 in the compensation region");
    s.number("compensation_gain", &D::compensation_gain).range(0.0, 4.0)
        .doc("k of eq. 25: 1 stops the drift, 2 mirrors it");
    s.number("compensation_min_speed", &D::compensation_min_speed).unit("m/s").range(0.0, 1.0)
        .doc("below this speed the input passes unchanged");
    s.number("compensation_hysteresis_deg", &D::compensation_hysteresis_deg).unit("deg")
        .range(0.0, 45.0)
        .doc("once applied, eq. 25 stays on this far outside a band's edges");
    s.list<CompensationBand>("compensation_bands", &D::compensation_bands,
                             compensationBandSchema(), 1)
        .defaultText("[{offset_min_deg: -25, offset_max_deg: 25}]")
        .doc("where eq. 25 applies: offsets of the input from pure pull, by speed band");
    s.optionalNumber("wheel_speed_max", &D::wheel_speed_max).unit("rad/s").range(0.0, 1000.0)
        .openLow().defaultText("the parameter set's").doc("each drive wheel, at most the set's");
    s.optionalNumber("platform_speed_max", &D::platform_speed_max).unit("rad/s")
        .range(0.0, 1000.0).openLow().defaultText("the parameter set's")
        .doc("the platform joint, at most the set's");
    s.number("wheel_accel_max", &D::wheel_accel_max).unit("rad/s^2").range(0.0, 1e4).openLow()
        .doc("each drive wheel");
    s.number("platform_accel_max", &D::platform_accel_max).unit("rad/s^2").range(0.0, 1e4)
        .openLow().doc("the platform joint");
    const auto noLimit = [&s](const char* key, std::optional<double> D::*m, const char* unit,
                              double hi, const char* doc) {
      s.optionalNumber(key, m).unit(unit).range(0.0, hi).openLow().defaultText("no limit")
          .doc(doc);
    };
    noLimit("wheel_jerk_max", &D::wheel_jerk_max, "rad/s^3", 1e6, "each drive wheel's jerk");
    noLimit("platform_jerk_max", &D::platform_jerk_max, "rad/s^3", 1e6, "the platform joint's jerk");
    noLimit("body_forward_speed_max", &D::body_forward_speed_max, "m/s", 100.0,
            "linear.x in base_link, forwards (diff_drive: linear/x/max_velocity)");
    noLimit("body_backward_speed_max", &D::body_backward_speed_max, "m/s", 100.0,
            "linear.x backwards, its magnitude (diff_drive: -linear/x/min_velocity)");
    noLimit("body_lateral_speed_max", &D::body_lateral_speed_max, "m/s", 100.0,
            "the magnitude of linear.y in base_link");
    noLimit("body_turn_rate_max", &D::body_turn_rate_max, "rad/s", 100.0,
            "the magnitude of angular.z (diff_drive: angular/z/max_velocity)");
    noLimit("body_accel_max", &D::body_accel_max, "m/s^2", 1000.0,
            "of linear.x and of linear.y (diff_drive: linear/x/max_acceleration)");
    noLimit("body_angular_accel_max", &D::body_angular_accel_max, "rad/s^2", 1000.0,
            "of angular.z (diff_drive: angular/z/max_acceleration)");
    noLimit("body_jerk_max", &D::body_jerk_max, "m/s^3", 1e5,
            "of linear.x and of linear.y (diff_drive: linear/x/max_jerk)");
    noLimit("body_angular_jerk_max", &D::body_angular_jerk_max, "rad/s^3", 1e5,
            "of angular.z (diff_drive: angular/z/max_jerk)");
    s.include(dynamicBoundsSchema(), [](D& d) { return &d.dynamics; });
    s.number("dynamic_lookahead", &D::dynamic_lookahead).unit("s").range(0.0, 1.0)
        .doc("while the acceleration or jerk limits hold the axes back, the limiter also slows "
             "down where holding their rates this long would cross a bound; 0: never");
    s.boolean("dynamic_loop_response", &D::dynamic_loop_response)
        .doc("the limiter also holds each step to what the PLC's velocity loops will do with it, "
             "from the feedback's torques; a loaded robot whose loops lag is then held back more "
             "(docs/model.md#the-dynamic-limiter)");
    s.number("encoder_spike_factor", &D::encoder_spike_factor).range(1.0, 100.0).openLow()
        .doc("an encoder sample faster than this times the axis' speed limit is a spike");
    s.number("initial_caster_deg", &D::initial_caster_deg).unit("deg").range(-360.0, 360.0)
        .doc("the caster's assumed angle until it is measured or estimated");
    s.integer<int>("velocity_rolling_window_size", &D::velocity_rolling_window_size)
        .range(1, 1000)
        .doc("feedback intervals the odometry's twist is the mean of (N at 4 ms: N x 2 ms late)");
    s.boolean("open_loop", &D::open_loop)
        .doc("odometry by integrating the command rather than the encoders");
    s.number("wheel_radius_multiplier", &D::wheel_radius_multiplier).range(0.5, 2.0)
        .doc("the odometry's wheel radius is the parameter set's R times this (calibration)");
    s.number("wheel_separation_multiplier", &D::wheel_separation_multiplier).range(0.5, 2.0)
        .doc("the odometry's wheel separation is the parameter set's d2 times this");
    s.boolean("publish_cmd", &D::publish_cmd)
        .doc("the limited, compensated command as TwistStamped on cmd_vel_out (base_link)");
    s.boolean("allow_multiple_cmd_vel_publishers", &D::allow_multiple_cmd_vel_publishers)
        .doc("false: brake, and warn, while more than one node publishes cmd_vel");
    s.boolean("start_enabled", &D::start_enabled)
        .doc("drive at once (sim.launch) or wait for ~enable (robot.launch)");
    s.text("lcm_url", &D::lcm_url).nonEmpty().check(odd::link::udpmUrlRule())
        .doc("LCM's UDP multicast (drive_node receives it without LCM's thread)");
    s.text("channel_command", &D::channel_command).check(odd::link::lcmChannelRule())
        .doc("LCM channel of axis_command_t (out)");
    s.text("channel_feedback", &D::channel_feedback).check(odd::link::lcmChannelRule())
        .doc("LCM channel of axis_feedback_t (in)");
    s.text("channel_status", &D::channel_status).check(odd::link::lcmChannelRule())
        .doc("LCM channel of bridge_status_t (in)");
    s.number("publish_rate", &D::publish_rate).unit("Hz").range(1.0, 250.0)
        .doc("odom, tf, joint_states, chassis_state (at most one a period)");
    s.number("diagnostic_period", &D::diagnostic_period).unit("s").range(0.01, 60.0)
        .doc("of /diagnostics (diagnostic_updater's own parameter)");
    s.boolean("enable_odom_tf", &D::enable_odom_tf).doc("publish odom -> base_link");
    s.text("odom_frame", &D::odom_frame).check(rules::frameName()).doc("the odometry's frame");
    s.text("base_frame", &D::base_frame).check(rules::frameName()).doc("the platform's frame");
    s.numbers<6>("pose_covariance_diagonal", &D::pose_covariance_diagonal).range(0.0, 1e9)
        .doc("odom's pose covariance: x, y, z, roll, pitch, yaw");
    s.numbers<6>("twist_covariance_diagonal", &D::twist_covariance_diagonal).range(0.0, 1e9)
        .doc("odom's twist covariance");
    s.rule([](const D& d) -> std::string {
      return d.odom_frame == d.base_frame ? "'odom_frame' and 'base_frame' must differ" : "";
    });
    s.rule([](const D& d) {
      return odd::link::distinctChannelsProblem(d.channel_command, d.channel_feedback,
                                                d.channel_status);
    });
    return s;
  }();
  return schema;
}

drive::DriveSettings driveSettings(const DriveNode& n, const RobotParams& robot) {
  drive::DriveSettings d = drive::DriveSettings::defaults(robot);
  d.period = n.period;
  d.mux.cmd_vel_timeout = n.cmd_vel_timeout;
  d.mux.setpoint_timeout = n.setpoint_timeout;
  d.mux.omega_filter = n.omega_filter;
  d.mux.omega_step = n.omega_step;
  d.compensation.enabled = n.compensation_enabled;
  d.compensation.gain = n.compensation_gain;
  d.compensation.min_speed = n.compensation_min_speed;
  d.compensation.hysteresis = deg2rad(n.compensation_hysteresis_deg);
  d.compensation.region = compensationRegion(n.compensation_bands, "drive_node: 'compensation_bands'");
  auto atMostTheSets = [&](const std::optional<double>& v, double set, const char* key) {
    if (v && !(*v <= set)) {
      throw config::Error(std::string("drive_node: '") + key + "' = " +
                          config::detail::formatNumber(*v) + " rad/s is above the parameter set " +
                          robot.name + "'s " + config::detail::formatNumber(set) + " rad/s");
    }
    return v.value_or(set);
  };
  d.wheel_speed_max = atMostTheSets(n.wheel_speed_max, robot.wheel_speed_max, "wheel_speed_max");
  d.platform_speed_max =
      atMostTheSets(n.platform_speed_max, robot.platform_speed_max, "platform_speed_max");
  d.accel_max = Vector3(n.wheel_accel_max, n.wheel_accel_max, n.platform_accel_max);
  const double none = drive::kInfinity;
  d.jerk_max = Vector3(n.wheel_jerk_max.value_or(none), n.wheel_jerk_max.value_or(none),
                       n.platform_jerk_max.value_or(none));
  d.body.forward_speed = n.body_forward_speed_max.value_or(none);
  d.body.backward_speed = n.body_backward_speed_max.value_or(none);
  d.body.lateral_speed = n.body_lateral_speed_max.value_or(none);
  d.body.turn_rate = n.body_turn_rate_max.value_or(none);
  d.body.accel = n.body_accel_max.value_or(none);
  d.body.angular_accel = n.body_angular_accel_max.value_or(none);
  d.body.jerk = n.body_jerk_max.value_or(none);
  d.body.angular_jerk = n.body_angular_jerk_max.value_or(none);
  d.dynamics = n.dynamics;
  d.lookahead = n.dynamic_lookahead;
  d.loop_response = n.dynamic_loop_response;
  d.odometry.velocity_window = n.velocity_rolling_window_size;
  d.odometry.open_loop = n.open_loop;
  d.odometry.wheel_radius_multiplier = n.wheel_radius_multiplier;
  d.odometry.wheel_separation_multiplier = n.wheel_separation_multiplier;
  d.odometry.spike_rate = n.encoder_spike_factor * speedLimits(robot);
  d.odometry.initial_beta = deg2rad(n.initial_caster_deg);
  d.validate(robot);
  return d;
}

const std::vector<std::string>& driveReconfigurableKeys() {
  static const std::vector<std::string> keys = {
      "compensation_enabled",    "compensation_gain",
      "wheel_speed_max",         "platform_speed_max",
      "wheel_accel_max",         "platform_accel_max",
      "cmd_vel_timeout",         "publish_rate",
      "enable_odom_tf",          "dynamic_limits",
      "dynamic_torque_fraction", "dynamic_traction_use_max",
      "dynamic_margin_min"};
  return keys;
}

}  // namespace odd::settings
