#include "offset_diff_drive/scenario.h"

#include <cmath>
#include <filesystem>

#include "offset_diff_drive/regions.h"
#include "offset_diff_drive/settings_schema.h"
#include "yaml_util.h"

namespace odd {
namespace {

namespace fs = std::filesystem;
using yaml::finiteDouble;
using yaml::rejectUnknownKeys;
using yaml::require;

double optional(const YAML::Node& map, const char* key, double fallback) {
  const YAML::Node n = map[key];
  return n ? finiteDouble(n, key) : fallback;
}

// An angle given in degrees under `<key>_deg` [rad]; fallback if absent.
double angleDeg(const YAML::Node& map, const std::string& key, double fallback_rad) {
  const std::string k = key + "_deg";
  const YAML::Node n = map[k];
  return n ? deg2rad(finiteDouble(n, k)) : fallback_rad;
}

double positive(const YAML::Node& map, const char* key, const std::string& section) {
  const double v = finiteDouble(require(map, key, section), key);
  if (!(v > 0.0)) throw config::Error("'" + section + "." + key + "' must be > 0");
  return v;
}

Path loadPath(const YAML::Node& n) {
  rejectUnknownKeys(n, {"start", "heading_deg", "segments"}, "command.path");
  const YAML::Node start = require(n, "start", "command.path");
  if (!start.IsSequence() || start.size() != 2) {
    throw config::Error("'command.path.start' must be [x, y] in metres");
  }
  Path path(Vec2(finiteDouble(start[0], "start[0]"), finiteDouble(start[1], "start[1]")),
            angleDeg(n, "heading", 0.0));
  const YAML::Node segs = require(n, "segments", "command.path");
  if (!segs.IsSequence() || segs.size() == 0) {
    throw config::Error("'command.path.segments' must be a non-empty list");
  }
  for (size_t i = 0; i < segs.size(); ++i) {
    const std::string where = "command.path.segments[" + std::to_string(i) + "]";
    const YAML::Node s = segs[i];
    rejectUnknownKeys(s, {"arc", "line"}, where);
    if (s["line"]) {
      const double len = finiteDouble(s["line"], "line");
      if (!(len > 0.0)) throw config::Error("'" + where + ".line' must be a length > 0 [m]");
      path.append(0.0, len);
    } else if (s["arc"]) {
      const YAML::Node a = s["arc"];
      rejectUnknownKeys(a, {"radius", "angle_deg"}, where + ".arc");
      const double r = positive(a, "radius", where + ".arc");
      const double ang =
          deg2rad(finiteDouble(require(a, "angle_deg", where + ".arc"), "angle_deg"));
      if (ang == 0.0) throw config::Error("'" + where + ".arc.angle_deg' must not be 0");
      path.append((ang > 0 ? 1.0 : -1.0) / r, r * std::abs(ang));  // CCW for positive angles
    } else {
      throw config::Error("'" + where + "' must be {line: L} or {arc: {radius, angle_deg}}");
    }
  }
  return path;
}

void loadCommand(const YAML::Node& n, Scenario& sc) {
  rejectUnknownKeys(n,
                    {"trapezoid", "profile", "path", "strategy", "v_max", "a_max", "radius_margin",
                     "ramp_length", "replan_period", "lookahead", "dynamic_profile"},
                    "command");
  const int kinds = (n["trapezoid"] ? 1 : 0) + (n["profile"] ? 1 : 0) + (n["path"] ? 1 : 0);
  if (kinds != 1) throw config::Error("'command' needs exactly one of trapezoid, profile, path");
  if (n["trapezoid"]) {
    const YAML::Node t = n["trapezoid"];
    rejectUnknownKeys(t, {"direction_deg", "speed", "duration", "ramp_fraction"},
                      "command.trapezoid");
    sc.profile =
        VelocityProfile::trapezoid(
            deg2rad(
                finiteDouble(require(t, "direction_deg", "command.trapezoid"), "direction_deg")),
            positive(t, "speed", "command.trapezoid"), positive(t, "duration", "command.trapezoid"),
            optional(t, "ramp_fraction", 0.25), Vec2::Zero())
            .breakpoints();
  } else if (n["profile"]) {
    const YAML::Node rows = n["profile"];
    if (!rows.IsSequence())
      throw config::Error("'command.profile' must be a list of [t, vx, vy, wp]");
    for (size_t i = 0; i < rows.size(); ++i) {
      const std::string where = "command.profile[" + std::to_string(i) + "]";
      if (!rows[i].IsSequence() || rows[i].size() != 4) {
        throw config::Error("'" + where + "' must be [t, vx, vy, wp] in s, m/s, m/s, rad/s");
      }
      sc.profile.push_back(
          {finiteDouble(rows[i][0], where + "[0]"),
           Vec2(finiteDouble(rows[i][1], where + "[1]"), finiteDouble(rows[i][2], where + "[2]")),
           finiteDouble(rows[i][3], where + "[3]")});
    }
    VelocityProfile check(sc.profile, Vec2::Zero());  // validates the breakpoints
  } else {
    sc.command = CommandKind::kPath;
    sc.path = loadPath(n["path"]);
    const std::string s = yaml::asString(require(n, "strategy", "command"), "strategy");
    if (s == "tangent_arcs") {
      sc.strategy = StrategyKind::kTangentArcs;
    } else if (s == "axle_icr") {
      sc.strategy = StrategyKind::kAxleIcr;
    } else {
      throw config::Error("'command.strategy' = '" + s + "': expected tangent_arcs or axle_icr");
    }
    sc.limits.v_max = positive(n, "v_max", "command");
    sc.limits.a_max = positive(n, "a_max", "command");
    sc.limits.radius_margin = optional(n, "radius_margin", sc.limits.radius_margin);
    sc.ramp_length = optional(n, "ramp_length", 0.0);
    sc.replan_period = optional(n, "replan_period", sc.replan_period);
    sc.lookahead = optional(n, "lookahead", sc.lookahead);
    if (const YAML::Node d = n["dynamic_profile"]) {
      sc.dynamic_profile = yaml::asBool(d, "command.dynamic_profile");
    }
  }
  if (sc.command == CommandKind::kProfile) {
    for (const char* k : {"strategy", "v_max", "a_max", "radius_margin", "ramp_length",
                          "replan_period", "lookahead", "dynamic_profile"}) {
      if (n[k]) throw config::Error(std::string("'command.") + k + "' applies only to a path");
    }
  }
}

CompensationSettings loadCompensation(const YAML::Node& n) {
  CompensationSettings s;
  if (!n) return s;
  rejectUnknownKeys(n, {"enabled", "gain", "min_speed", "hysteresis_deg", "region"},
                    "compensation");
  s.enabled = yaml::asBool(require(n, "enabled", "compensation"), "enabled");
  s.gain = optional(n, "gain", s.gain);
  s.min_speed = optional(n, "min_speed", s.min_speed);
  s.hysteresis = deg2rad(optional(n, "hysteresis_deg", 0.0));
  if (const YAML::Node r = n["region"]) {  // the bands as drive_node reads them
    s.region = compensationRegion(
        config::loadItems(compensationBandSchema(), r, "scenario", "compensation.region", "", 1),
        "compensation.region");
  }
  s.validate();
  return s;
}

Impact loadImpact(const YAML::Node& n, const std::string& where) {
  rejectUnknownKeys(n, {"start", "duration", "force", "point", "direction", "direction_deg"},
                    where);
  Impact im;
  im.start = finiteDouble(require(n, "start", where), "start");
  if (!(im.start >= 0.0)) throw config::Error("'" + where + ".start' must be >= 0");
  im.duration = positive(n, "duration", where);
  im.force = positive(n, "force", where);
  const std::string point = n["point"] ? yaml::asString(n["point"], "point") : "caster_fork";
  if (point == "caster_fork") {
    im.point = ForcePoint::kCasterFork;
  } else if (point == "centre") {
    im.point = ForcePoint::kCentre;
  } else {
    throw config::Error("'" + where + ".point' = '" + point + "': expected caster_fork or centre");
  }
  if (n["direction_deg"]) {
    if (n["direction"]) throw config::Error("'" + where + "': give direction or direction_deg");
    im.direction = Impact::Direction::kWorld;
    im.world_angle = deg2rad(finiteDouble(n["direction_deg"], "direction_deg"));
  } else {
    const std::string d =
        n["direction"] ? yaml::asString(n["direction"], "direction") : "chassis_left";
    if (d == "chassis_left") {
      im.direction = Impact::Direction::kChassisLeft;
    } else if (d == "chassis_right") {
      im.direction = Impact::Direction::kChassisRight;
    } else {
      throw config::Error("'" + where + ".direction' = '" + d +
                          "': expected chassis_left, chassis_right (or direction_deg)");
    }
  }
  return im;
}

}  // namespace

Model parseModel(const std::string& name) {
  if (name == "kinematic") return Model::kKinematic;
  if (name == "inverse") return Model::kInverse;
  if (name == "forward") return Model::kForward;
  if (name == "ode") return Model::kOde;
  throw config::Error("model '" + name + "' is not one of kinematic, inverse, forward, ode");
}

const char* toString(Model m) {
  switch (m) {
    case Model::kKinematic:
      return "kinematic";
    case Model::kInverse:
      return "inverse";
    case Model::kForward:
      return "forward";
    case Model::kOde:
      return "ode";
  }
  return "unknown";
}

Vec2 Impact::forceAt(const Configuration& c) const {
  switch (direction) {
    case Direction::kChassisLeft:
      return force * chassisLeft(c.thetaC());
    case Direction::kChassisRight:
      return -force * chassisLeft(c.thetaC());
    case Direction::kWorld:
      break;
  }
  return force * unit(world_angle);
}

namespace {

// The `physics:` section (docs/scenarios.md): the ode model's contact and floor.
PhysicsSettings loadPhysics(const YAML::Node& n) {
  rejectUnknownKeys(n, {"contact_stiffness", "contact_damping", "mu_rolling", "mu_lateral",
                        "tyre_slip", "patches", "max_speed"},
                    "physics");
  PhysicsSettings ph;
  ph.contact_stiffness = optional(n, "contact_stiffness", ph.contact_stiffness);
  ph.contact_damping = optional(n, "contact_damping", ph.contact_damping);
  ph.mu_rolling = optional(n, "mu_rolling", ph.mu_rolling);
  ph.mu_lateral = optional(n, "mu_lateral", ph.mu_lateral);
  ph.max_speed = optional(n, "max_speed", ph.max_speed);
  ph.tyre_slip = optional(n, "tyre_slip", ph.tyre_slip);
  if (const YAML::Node patches = n["patches"]) {  // as physics_node reads them
    ph.patches = config::loadItems(frictionPatchSchema(), patches, "scenario", "physics.patches", "");
  }
  ph.validate();
  return ph;
}

}  // namespace

Scenario loadScenario(const std::string& file) {
  const YAML::Node root = config::loadYamlFile(file, "scenario file");
  Scenario sc;
  try {
    rejectUnknownKeys(
        root,
        {"name", "description", "paper", "params", "model", "dt", "dynamics_dt", "integrator",
         "max_duration", "initial", "command", "hits", "impacts", "compensation", "physics",
         "payload"},
        "scenario");
    sc.name = root["name"] ? yaml::asString(root["name"], "name") : fs::path(file).stem().string();
    if (root["description"]) sc.description = yaml::asString(root["description"], "description");
    if (root["paper"]) sc.paper = yaml::asString(root["paper"], "paper");
    const std::string params = yaml::asString(require(root, "params", "scenario"), "params");
    const fs::path dir = fs::path(file).parent_path();
    const bool is_file = fs::path(params).extension() == ".yaml";
    if (is_file) {
      sc.params_path = (dir / params).lexically_normal().string();
    } else {
      // A set's name: the params folder beside the scenario's folder (config/params for the
      // built-in scenarios), else the package's own sets, so that a scenario copied anywhere
      // still finds "otbot1".
      const fs::path beside = (dir / ".." / "params" / (params + ".yaml")).lexically_normal();
      const fs::path builtin = fs::path(ODD_PARAMS_DIR) / (params + ".yaml");
      if (fs::exists(beside)) {
        sc.params_path = beside.string();
      } else if (fs::exists(builtin)) {
        sc.params_path = builtin.string();
      } else {
        throw config::Error("'params' = " + params + ": no parameter set of that name in " +
                            beside.parent_path().string() + " or " + ODD_PARAMS_DIR);
      }
    }
    if (root["model"]) sc.model = parseModel(yaml::asString(root["model"], "model"));
    sc.dt = positive(root, "dt", "scenario");
    if (root["dynamics_dt"]) sc.dynamics_dt = positive(root, "dynamics_dt", "scenario");
    const double ratio = sc.dt / sc.dynamics_dt;
    if (!(ratio >= 1.0 - 1e-9) || std::abs(ratio - std::round(ratio)) > 1e-6) {
      throw config::Error("'dt' must be a whole multiple of 'dynamics_dt'");
    }
    if (root["integrator"]) {
      const std::string m = yaml::asString(root["integrator"], "integrator");
      if (m == "rk4") {
        sc.integrator = Integrator::kRk4;
      } else if (m == "euler") {
        sc.integrator = Integrator::kEuler;
      } else {
        throw config::Error("'integrator' = '" + m + "': expected rk4 or euler");
      }
    }
    sc.max_duration = optional(root, "max_duration", 0.0);

    const YAML::Node init = require(root, "initial", "scenario");
    rejectUnknownKeys(init, {"x", "y", "theta_p_deg", "theta_c_deg", "beta_deg", "align"},
                      "initial");
    sc.x0 = optional(init, "x", 0.0);
    sc.y0 = optional(init, "y", 0.0);
    sc.theta_p0 = angleDeg(init, "theta_p", 0.0);
    sc.beta0 = angleDeg(init, "beta", 0.0);
    if (init["align"]) {
      const std::string a = yaml::asString(init["align"], "align");
      if (a == "pull_tangent") {
        sc.alignment = ChassisAlignment::kPullTangent;
      } else if (a == "gamma_goal") {
        sc.alignment = ChassisAlignment::kGammaGoal;
      } else {
        throw config::Error("'initial.align' = '" + a + "': expected pull_tangent or gamma_goal");
      }
      if (init["theta_c_deg"])
        throw config::Error("'initial': give theta_c_deg or align, not both");
    } else {
      sc.theta_c0 = deg2rad(finiteDouble(require(init, "theta_c_deg", "initial"), "theta_c_deg"));
    }

    loadCommand(require(root, "command", "scenario"), sc);
    if (sc.alignment != ChassisAlignment::kExplicit && sc.command != CommandKind::kPath) {
      throw config::Error("'initial.align' needs a path command");
    }
    if (sc.command == CommandKind::kPath && !init["x"] && !init["y"]) {
      sc.x0 = sc.path.at(0).position.x();
      sc.y0 = sc.path.at(0).position.y();
    }
    if (sc.command == CommandKind::kProfile && !init["x"] && !init["y"]) {
      sc.x0 = sc.y0 = 0.0;
    }

    if (const YAML::Node hits = root["hits"]) {
      if (!hits.IsSequence()) throw config::Error("'hits' must be a list");
      for (size_t i = 0; i < hits.size(); ++i) {
        const std::string where = "hits[" + std::to_string(i) + "]";
        rejectUnknownKeys(hits[i], {"start", "duration", "vx", "vy"}, where);
        Hit h;
        h.start = finiteDouble(require(hits[i], "start", where), "start");
        h.duration = positive(hits[i], "duration", where);
        h.v = Vec2(optional(hits[i], "vx", 0.0), optional(hits[i], "vy", 0.0));
        if (!(h.start >= 0.0)) throw config::Error("'" + where + ".start' must be >= 0");
        if (i > 0 && !(h.start >= sc.hits.back().start + sc.hits.back().duration)) {
          throw config::Error("'" + where + "' must start after the previous hit ends");
        }
        sc.hits.push_back(h);
      }
    }
    if (const YAML::Node impacts = root["impacts"]) {
      if (!impacts.IsSequence()) throw config::Error("'impacts' must be a list");
      for (size_t i = 0; i < impacts.size(); ++i) {
        sc.impacts.push_back(loadImpact(impacts[i], "impacts[" + std::to_string(i) + "]"));
      }
    }
    sc.compensation = loadCompensation(root["compensation"]);
    if (const YAML::Node ph = root["physics"]) sc.physics = loadPhysics(ph);
    if (const YAML::Node pl = root["payload"]) {
      rejectUnknownKeys(pl, {"mass", "x", "y", "height", "retune_platform_loop"}, "payload");
      Scenario::Payload q;
      q.mass = finiteDouble(require(pl, "mass", "payload"), "mass");
      q.x = finiteDouble(require(pl, "x", "payload"), "x");
      q.y = finiteDouble(require(pl, "y", "payload"), "y");
      q.height = finiteDouble(require(pl, "height", "payload"), "height");
      if (pl["retune_platform_loop"]) {
        q.retune_platform_loop = yaml::asBool(pl["retune_platform_loop"], "retune_platform_loop");
      }
      sc.payload = q;
    }
  } catch (const config::Error& e) {
    throw config::Error(file + ": " + e.what());
  }
  return sc;
}

RobotParams Scenario::robot() const {
  const RobotParams p = loadParams(params_path);
  if (!payload) return p;
  RobotParams loaded;
  try {
    loaded = p.withPayload(payload->mass, payload->x, payload->y, payload->height);
  } catch (const config::Error& e) {
    throw config::Error(name + ": payload: " + e.what());
  }
  if (payload->retune_platform_loop) {
    const double ratio = loaded.platformInertia() / p.platformInertia();
    loaded.platform_kp *= ratio;
    loaded.platform_ki *= ratio;
  }
  return loaded;
}

Configuration Scenario::initialConfiguration(const RobotParams& p) const {
  double theta_c = theta_c0;
  if (alignment != ChassisAlignment::kExplicit) {
    const PathPose start = path.at(0.0);
    // The velocity makes the angle gamma with e1: theta_c = heading - gamma.
    double gamma = kPi;
    if (alignment == ChassisAlignment::kGammaGoal) {
      gamma = gammaForCurvature(p.d1, start.curvature);
    }
    theta_c = start.heading - gamma;
  }
  return Configuration::fromPose(x0, y0, theta_p0, theta_c, beta0);
}

std::unique_ptr<CommandSource> Scenario::makeSource(const RobotParams& p) const {
  if (command == CommandKind::kProfile) {
    return std::make_unique<VelocityProfile>(profile, Vec2(x0, y0));
  }
  StrategyLimits l = limits;
  l.dt = dt;
  if (dynamic_profile) {  // planner_node's dynamic_limits with its default bounds
    auto d = std::make_shared<PathDynamics>();
    d->robot = p;
    d->bounds.enabled = true;
    l.dynamics = std::move(d);
  }
  if (strategy == StrategyKind::kAxleIcr) {
    return std::make_unique<AxleIcrStrategy>(p.d1, path, ramp_length, l);
  }
  return std::make_unique<TangentArcStrategy>(p.d1, path, l, replan_period, lookahead);
}

}  // namespace odd
