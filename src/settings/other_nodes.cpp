#include "offset_diff_drive/settings/other_nodes.h"

namespace odd::settings {

namespace rules = config::rules;

const config::Schema<PlannerNode>& plannerNodeSchema() {
  static const config::Schema<PlannerNode> schema = [] {
    using P = PlannerNode;
    config::Schema<P> s("planner_node");
    s.text("params_file", &P::params_file).required()
        .doc("the robot's parameter set (config/params/*.yaml)");
    s.text("strategy", &P::strategy).choices({"A", "B"})
        .doc("A: tangent arcs with replanning; B: axle ICR (paper section 5)");
    s.text("drive", &P::drive).choices({"pull", "push"}).doc("the drive direction");
    s.number("v_max", &P::v_max).unit("m/s").range(1e-3, 10.0)
        .doc("path speed, at most the wheels' limit");
    s.number("a_max", &P::a_max).unit("m/s^2").range(1e-3, 100.0).doc("path acceleration");
    s.number("period", &P::period).unit("s").range(1e-4, 0.1)
        .doc("one setpoint per bridge period");
    s.number("radius_margin", &P::radius_margin).range(1.0, 100.0)
        .doc("arcs not tighter than this times d1 (rule 2)");
    s.number("replan_period", &P::replan_period).unit("s").range(0.01, 60.0)
        .doc("strategy A's replanning");
    s.number("lookahead", &P::lookahead).unit("m").range(0.01, 100.0)
        .doc("strategy A's merge distance; B's join ahead on a path under the robot");
    s.number("ramp_length", &P::ramp_length).unit("m").range(0.0, 100.0)
        .doc("strategy B's curvature ramps, at most the shorter segment at each junction");
    s.number("xy_tolerance", &P::xy_tolerance).unit("m").range(1e-3, 10.0)
        .doc("arrived within this of the goal");
    s.number("point_path_tolerance", &P::point_path_tolerance).unit("m").range(1e-3, 1.0)
        .doc("a global planner's plan (a route of grid cells, no tangents) thinned to its "
             "corners within this (a 5 cm grid's staircase lies 3.5 cm off its diagonal), each "
             "rounded by an arc within this of it where the radius rule allows");
    s.number("yaw_tolerance", &P::yaw_tolerance).unit("rad").range(1e-3, 3.1416)
        .doc("... and with the platform within this of its heading");
    s.number("platform_rate_max", &P::platform_rate_max).unit("rad/s").range(1e-3, 100.0)
        .doc("turning the platform towards the goal's heading, at most the joint's limit");
    s.number("odom_timeout", &P::odom_timeout).unit("s").range(1e-3, 60.0)
        .doc("older odometry stops the robot");
    s.number("gamma_offset_max_deg", &P::gamma_offset_max_deg).unit("deg").range(1.0, 80.0)
        .doc("arcs no tighter than keeps gamma_goal this close to pure pull (push); keep it "
             "inside drive_node's compensation band, with margin");
    s.number("feedback_rate", &P::feedback_rate).unit("Hz").range(0.1, 250.0)
        .doc("of the move_base action's feedback");
    s.text("odom_frame", &P::odom_frame).check(rules::frameName())
        .doc("the frame goals are planned in; goals in others are turned into it by tf's "
             "latest transform");
    s.include(dynamicBoundsSchema(), [](P& p) { return &p.dynamics; });
    return s;
  }();
  return schema;
}

PlannerSettings plannerSettings(const PlannerNode& n, const RobotParams& robot) {
  PlannerSettings s;
  s.strategy = n.strategy == "A" ? PlannerSettings::Strategy::kA : PlannerSettings::Strategy::kB;
  s.drive = n.drive == "pull" ? Drive::kPull : Drive::kPush;
  const double v_limit = robot.wheel_speed_max * robot.R;
  if (!(n.v_max <= v_limit)) {
    throw config::Error("planner_node: 'v_max' = " + config::detail::formatNumber(n.v_max) +
                        " m/s is above what the wheels of " + robot.name + " reach, " +
                        config::detail::formatNumber(v_limit) + " m/s");
  }
  if (!(n.platform_rate_max <= robot.platform_speed_max)) {
    throw config::Error(
        "planner_node: 'platform_rate_max' = " + config::detail::formatNumber(n.platform_rate_max) +
        " rad/s is above the platform joint's limit of " + robot.name + ", " +
        config::detail::formatNumber(robot.platform_speed_max) + " rad/s");
  }
  s.limits.v_max = n.v_max;
  s.limits.a_max = n.a_max;
  s.limits.dt = n.period;
  s.limits.radius_margin = n.radius_margin;
  s.replan_period = n.replan_period;
  s.lookahead = n.lookahead;
  s.ramp_length = n.ramp_length;
  s.xy_tolerance = n.xy_tolerance;
  s.point_path_tolerance = n.point_path_tolerance;
  s.yaw_tolerance = n.yaw_tolerance;
  s.platform_rate_max = n.platform_rate_max;
  s.odom_timeout = n.odom_timeout;
  s.gamma_offset_max = deg2rad(n.gamma_offset_max_deg);
  s.dynamics = n.dynamics;
  s.validate();
  return s;
}

const config::Schema<MarkersNode>& markersNodeSchema() {
  static const config::Schema<MarkersNode> schema = [] {
    using M = MarkersNode;
    config::Schema<M> s("markers_node");
    s.include(driveNodeSchema(), [](M& m) { return &m.drive; });
    s.number("region_radius", [](M& m) { return &m.markers.region_radius; }).unit("m")
        .range(0.01, 100.0).doc("of the push/pull half-discs");
    s.number("arrow_scale", [](M& m) { return &m.markers.arrow_scale; }).unit("m per m/s")
        .range(0.0, 100.0).doc("of the velocity arrows");
    s.number("margin_ok", [](M& m) { return &m.markers.margin_ok; }).unit("m").range(0.0, 10.0)
        .doc("tip-over margin drawn green above, yellow below, red below 0");
    s.boolean("odom_tf", &M::odom_tf)
        .doc("turn odom into odom -> base_link (replay.launch: a bag has no /tf)");
    return s;
  }();
  return schema;
}

std::string markersOwnParameters() {
  std::vector<config::FieldInfo> own;
  for (const config::FieldInfo& f : markersNodeSchema().fields()) {
    if (!driveNodeSchema().field(f.key)) own.push_back(f);
  }
  return config::detail::markdownTable(own);
}

Configuration PhysicsNode::start() const {
  return Configuration::fromPose(initial_pose[0], initial_pose[1], initial_pose[2],
                                 initial_chassis_yaw.value_or(initial_pose[2]),
                                 deg2rad(initial_caster_deg));
}

const config::Schema<PhysicsNode>& physicsNodeSchema() {
  static const config::Schema<PhysicsNode> schema = [] {
    using P = PhysicsNode;
    config::Schema<P> s("physics_node");
    s.text("params_file", &P::params_file).required()
        .doc("the robot's parameter set (config/params/*.yaml)");
    s.number("step", [](P& p) { return &p.physics.step; }).unit("s").range(1e-5, 0.01)
        .doc("dWorldStep and the PLC cycle: the drives' loops run at this period");
    s.number("contact_stiffness", [](P& p) { return &p.physics.contact_stiffness; })
        .unit("N/m").range(0.0, 1e12).openLow().doc("each wheel's ground contact as a spring ...");
    s.number("contact_damping", [](P& p) { return &p.physics.contact_damping; }).unit("N s/m")
        .range(0.0, 1e9).openLow().doc("... and damper: ODE's ERP and CFM follow with the step");
    s.number("mu_rolling", [](P& p) { return &p.physics.mu_rolling; }).range(-1.0, 10.0)
        .doc("Coulomb friction along the rolling direction; negative: the set's mu");
    s.number("mu_lateral", [](P& p) { return &p.physics.mu_lateral; }).range(-1.0, 10.0)
        .doc("and across it; negative: the set's mu");
    s.number("tyre_slip", [](P& p) { return &p.physics.tyre_slip; }).unit("m/s per N")
        .range(0.0, 1.0).openLow().doc("the tyres' slip per newton below the friction limit");
    s.number("max_speed", [](P& p) { return &p.physics.max_speed; }).unit("m/s")
        .range(0.0, 1000.0).openLow()
        .doc("any body faster is an exploding simulation: the PLC reports FAULT");
    s.list<FrictionPatch>(
         "patches", [](P& p) { return &p.physics.patches; }, frictionPatchSchema())
        .doc("floor regions of other friction");
    s.number("deceleration", [](P& p) { return &p.standin.deceleration; }).unit("rad/s^2")
        .range(0.0, 1000.0).openLow().doc("the PLC's own stop on TIMEOUT, fastest axis");
    s.boolean("caster_encoder", [](P& p) { return &p.standin.caster_encoder; })
        .doc("report the caster angle with CASTER_VALID");
    s.number("drop_fraction", [](P& p) { return &p.standin.faults.drop_fraction; }).range(0.0, 1.0)
        .doc("fault injection: replies not sent");
    s.number("corrupt_fraction", [](P& p) { return &p.standin.faults.corrupt_fraction; })
        .range(0.0, 1.0).doc("fault injection: replies with a flipped bit");
    s.integer<std::uint64_t>("fault_seed", [](P& p) { return &p.standin.faults.seed; })
        .range(0.0, 9e15).doc("the fault injection's random seed");
    s.numbers<3>("initial_pose", &P::initial_pose).range(-1e4, 1e4)
        .doc("platform axis x, y [m] and heading theta_p [rad] in world");
    s.optionalNumber("initial_chassis_yaw", &P::initial_chassis_yaw).unit("rad")
        .range(-100.0, 100.0).defaultText("initial_pose's heading")
        .doc("the chassis heading theta_c");
    s.number("initial_caster_deg", &P::initial_caster_deg).unit("deg").range(-360.0, 360.0)
        .doc("beta: -90 trails the chassis when it pushes (as drive_node assumes)");
    s.text("address", &P::address).check(rules::ipv4()).doc("the PLC's socket");
    s.integer<int>("port", &P::port).range(1, 65535).doc("the PLC's UDP port");
    s.text("bridge_address", &P::bridge_address).check(rules::orEmpty(rules::ipv4()))
        .doc("accept commands from this address only; \"\": from anywhere");
    s.integer<int>("bridge_port", &P::bridge_port).range(0, 65535)
        .doc("... and from this port only; 0: any");
    s.number("max_lag", &P::max_lag).unit("s").range(1e-5, 1.0)
        .doc("behind the wall clock by more: steps are skipped, not raced");
    s.integer<int>("realtime_priority", &P::realtime_priority).range(0, 99)
        .doc("SCHED_FIFO priority of the simulation thread; 0: none");
    s.number("publish_rate", &P::publish_rate).unit("Hz").range(1.0, 1000.0)
        .doc("ground_truth/odom, its tf and ground_truth/contacts");
    s.number("diagnostic_period", &P::diagnostic_period).unit("s").range(0.01, 60.0)
        .doc("of /diagnostics (diagnostic_updater's own parameter)");
    s.boolean("publish_tf", &P::publish_tf).doc("world -> ground_truth/base_link");
    s.text("world_frame", &P::world_frame).check(rules::frameName())
        .doc("the ground truth's frame");
    s.text("base_frame", &P::base_frame).check(rules::frameName())
        .doc("the ground truth's platform frame");
    s.text("odom_frame", &P::odom_frame).check(rules::orEmpty(rules::frameName()))
        .doc("a static world -> odom at the start pose; \"\": none");
    s.rule([](const P& p) -> std::string {
      if (!(p.max_lag >= p.physics.step)) {
        return "'max_lag' = " + config::detail::formatNumber(p.max_lag) +
               " s must be at least one 'step'";
      }
      if (p.world_frame == p.base_frame || p.odom_frame == p.world_frame ||
          p.odom_frame == p.base_frame) {
        return "'world_frame', 'base_frame' and 'odom_frame' must be distinct names";
      }
      return "";
    });
    return s;
  }();
  return schema;
}

YAML::Node scenarioNodeParameters(const Scenario& sc, const RobotParams& p) {
  const Configuration q = sc.initialConfiguration(p);
  YAML::Node physics;
  physics["initial_pose"].push_back(q.q[kX]);
  physics["initial_pose"].push_back(q.q[kY]);
  physics["initial_pose"].push_back(q.q[kThetaP]);
  physics["initial_pose"].SetStyle(YAML::EmitterStyle::Flow);
  physics["initial_chassis_yaw"] = q.thetaC();
  physics["initial_caster_deg"] = rad2deg(q.beta());
  const CompensationSettings& c = sc.compensation;
  YAML::Node drive;
  drive["compensation_enabled"] = c.enabled;
  drive["compensation_gain"] = c.gain;
  drive["compensation_min_speed"] = c.min_speed;
  drive["compensation_hysteresis_deg"] = rad2deg(c.hysteresis);
  for (const CompensationBand& b : c.region.bands()) {
    YAML::Node band;
    band.SetStyle(YAML::EmitterStyle::Flow);
    band["speed_min"] = b.speed_min;
    if (std::isfinite(b.speed_max)) band["speed_max"] = b.speed_max;
    band["offset_min_deg"] = rad2deg(b.offset_min);
    band["offset_max_deg"] = rad2deg(b.offset_max);
    drive["compensation_bands"].push_back(band);
  }
  drive["initial_caster_deg"] = rad2deg(q.beta());
  YAML::Node out;
  out["physics_node"] = physics;
  out["drive_node"] = drive;
  if (sc.command == CommandKind::kPath) {  // the strategy, as planner_node drives it
    YAML::Node planner;
    const bool a = sc.strategy == StrategyKind::kTangentArcs;
    planner["strategy"] = a ? "A" : "B";
    planner["v_max"] = sc.limits.v_max;
    planner["a_max"] = sc.limits.a_max;
    planner["period"] = sc.dt;
    planner["radius_margin"] = sc.limits.radius_margin;
    if (a) {
      planner["replan_period"] = sc.replan_period;
      planner["lookahead"] = sc.lookahead;
    } else {
      planner["ramp_length"] = sc.ramp_length;
    }
    planner["dynamic_limits"] = sc.dynamic_profile;
    out["planner_node"] = planner;
  }
  if (sc.payload) {  // the set with the payload, which both nodes load instead of the file's
    YAML::Node set;
    for (const auto& [key, value] : paramValues(p)) set[key] = value;
    out["parameter_set"] = set;
  }
  return out;
}

}  // namespace odd::settings
