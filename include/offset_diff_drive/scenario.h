// Scenario files (config/scenarios/*.yaml): parameter set, initial state, command, disturbances,
// strategy and compensation settings. The format is documented in docs/scenarios.md.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "offset_diff_drive/compensation.h"
#include "offset_diff_drive/dynamics.h"
#include "offset_diff_drive/kinematics.h"
#include "offset_diff_drive/params.h"
#include "offset_diff_drive/path.h"
#include "offset_diff_drive/physics_settings.h"
#include "offset_diff_drive/strategies.h"

namespace odd {

/// A velocity "hit" (paper section 7.2): added to the input command before compensation.
struct Hit {
  double start = 0;       ///< [s]
  double duration = 0;    ///< [s]
  Vec2 v = Vec2::Zero();  ///< world frame [m/s]
  bool activeAt(double t) const { return t >= start && t < start + duration; }
};

/// An external force on the robot (paper Fig. 9: a blow to the caster fork), for the dynamic
/// models. Its direction is fixed in the world or turns with the chassis.
struct Impact {
  enum class Direction { kChassisLeft, kChassisRight, kWorld };
  double start = 0;     ///< [s]
  double duration = 0;  ///< [s]
  double force = 0;     ///< magnitude [N]
  ForcePoint point = ForcePoint::kCasterFork;
  Direction direction = Direction::kChassisLeft;
  double world_angle = 0;  ///< [rad] for kWorld
  bool activeAt(double t) const { return t >= start && t < start + duration; }
  /// The force [N], world frame, for the robot in configuration c.
  Vec2 forceAt(const Configuration& c) const;
};

/// Models of the scenario runner.
enum class Model {
  kKinematic,  ///< perfect velocity tracking at the command period
  kInverse,    ///< the kinematic motion, with torques and contact forces by inverse dynamics
  kForward,    ///< forward dynamics driven by per-axis motor velocity loops with saturation
  kOde,        ///< the same motor loops driving the ODE model (src/physics): contacts, slip, lift
};

/// "kinematic", "inverse", "forward" or "ode"; anything else throws config::Error naming it.
Model parseModel(const std::string& name);
const char* toString(Model m);

/// How the initial chassis heading is chosen.
enum class ChassisAlignment {
  kExplicit,     ///< theta_c given
  kPullTangent,  ///< pure pull direction tangent to the path at its start (rule 1)
  kGammaGoal,    ///< velocity at gamma_goal of the path's first curvature (rule 1, curved start)
};

enum class CommandKind { kProfile, kPath };
enum class StrategyKind { kNone, kTangentArcs, kAxleIcr };

struct Scenario {
  std::string name;
  std::string description;
  std::string paper;        ///< what the paper reports, for reports
  std::string params_path;  ///< resolved path of the parameter set
  Model model = Model::kKinematic;
  double dt = 0.004;                         ///< command period [s]
  double dynamics_dt = 0.001;                ///< forward model step [s]; dt must be a multiple
  Integrator integrator = Integrator::kRk4;  ///< forward model
  double max_duration = 0;  ///< [s] hard stop (0: 1.5 x the planned duration + 1 s)

  // Initial state [m], [rad].
  double x0 = 0, y0 = 0, theta_p0 = 0, theta_c0 = 0, beta0 = 0;
  ChassisAlignment alignment = ChassisAlignment::kExplicit;

  CommandKind command = CommandKind::kProfile;
  std::vector<VelocityProfile::Breakpoint> profile;  ///< kProfile
  Path path;                                         ///< kPath: the reference path
  StrategyKind strategy = StrategyKind::kNone;
  StrategyLimits limits;
  double ramp_length = 0.0;    ///< axle ICR [m]
  double replan_period = 1.0;  ///< tangent arcs [s]
  double lookahead = 1.0;      ///< tangent arcs [m]
  /// The strategy's speed profile bounded by the robot's dynamics (planner_node's
  /// dynamic_limits, its default bounds: path_dynamics.h).
  bool dynamic_profile = false;

  std::vector<Hit> hits;
  std::vector<Impact> impacts;
  CompensationSettings compensation;
  PhysicsSettings physics;  ///< the ode model's (section `physics:`)
  /// A payload on the platform (section `payload:`): mass [kg], x, y [m] in the platform frame,
  /// height [m] of its centre of mass; replaces the parameter set's. With
  /// retune_platform_loop the platform's velocity loop gains (platform_kp, platform_ki) are
  /// multiplied by the platform's inertia ratio, loaded to unloaded, as a servo drive's
  /// load-inertia setting does: the loop keeps the poles it had without the payload.
  struct Payload {
    double mass = 0, x = 0, y = 0, height = 0;
    bool retune_platform_loop = false;
  };
  std::optional<Payload> payload;

  /// The robot of the run: the parameter set, with the scenario's payload when it has one.
  RobotParams robot() const;

  /// The configuration at t = 0 (resolving the chassis alignment against the path).
  Configuration initialConfiguration(const RobotParams& p) const;
  /// A fresh command source for one run.
  std::unique_ptr<CommandSource> makeSource(const RobotParams& p) const;
};

/// Loads and validates a scenario. `params: NAME` resolves to ../params/NAME.yaml beside the
/// scenario's folder; a value ending in .yaml is a path relative to the scenario file. Unknown
/// keys, missing fields and non-finite numbers throw config::Error naming the file and the key.
Scenario loadScenario(const std::string& path);

}  // namespace odd
