// The scenario runner and its three models (docs/scenarios.md):
//  - kinematic: perfect velocity tracking at the command period. Every period the task-space
//    command, after compensation and speed limits, becomes axis rates held for the period, as
//    the PLC holds them.
//  - inverse: the kinematic motion, with the motor torques and contact forces that produce it by
//    inverse dynamics (eq. 30); the axis rates ramp from one command to the next.
//  - forward: forward dynamics (eq. 28) at dynamics_dt, driven by per-axis PI velocity loops
//    whose torques saturate at the motor limits; commands held for the command period.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "offset_diff_drive/compensation.h"
#include "offset_diff_drive/dynamics.h"
#include "offset_diff_drive/regions.h"
#include "offset_diff_drive/scenario.h"
#include "offset_diff_drive/strategies.h"

namespace odd {

/// Thrown when a run cannot go on (a non-finite command or state), naming the time.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One row of the trajectory: the state at t and the rates over [t, t + step).
struct Sample {
  double t = 0;                  ///< [s]
  Configuration q;               ///< state at t
  Vector8 qd = Vector8::Zero();  ///< rates of q (held over the period for the kinematic model)
  Setpoint cmd;                  ///< command before compensation (hits included) [m/s], [rad/s]
  Vec2 v = Vec2::Zero();         ///< commanded velocity of p after compensation and limits [m/s]
  double wp = 0;                 ///< commanded platform rate after limits [rad/s]
  double gamma = kPi;            ///< of the velocity of p [rad]; held while stopped
  double gamma_goal = kPi;       ///< [rad]; held while stopped
  Region region = Region::kNeutral;  ///< of the velocity of p; kNeutral (0) also while stopped
  bool moving = false;               ///< p moves (kinematic: the command is not zero)
  CompensationStatus compensation = CompensationStatus::kStopped;
  double limit_scale = 1;     ///< speed-limit scaling applied (1: none)
  double tipover_margin = 0;  ///< [m]
  double path_error = 0;      ///< [m] distance from the intended trajectory / path
  bool rate_limited = false;  ///< a rate filter (RateFilter) changed the period's axis rates

  // Dynamic models only.
  Vector3 tau = Vector3::Zero();          ///< motor torques (left, right, platform) [N m]
  std::array<double, 3> contact_force{};  ///< |F| left, right, caster [N]
  double friction_demand = 0;             ///< [N]
  double traction_use_max = 0;            ///< [-]
  double kinetic_energy = 0;              ///< [J]

  // The ode model only: per contact (left, right, caster).
  std::array<double, 3> normal_load{};  ///< [N] (the others: static loads)
  std::array<double, 3> slip{};         ///< speed of the contact point over the floor [m/s]
  std::array<bool, 3> lifted{};         ///< the wheel is off the floor

  double gammaErr() const { return wrapAngle(gamma - gamma_goal); }
};

/// A heading within this of the undisturbed one counts as recovered [rad] (1 deg).
constexpr double kHeadingRecovered = kPi / 180.0;

/// What happened around one disturbance (a hit or an impact), from its start to the next
/// disturbance's start (or the end of the run). Deviations are from the undisturbed heading:
/// theta_c when the first disturbance starts.
struct DisturbanceReport {
  std::string kind;                ///< "hit" or "impact"
  double start = 0, duration = 0;  ///< [s]
  double max_deviation = 0;        ///< max |theta_c - undisturbed| in the window [rad]
  double t_max_deviation = 0;      ///< when it was largest [s]
  double final_deviation = 0;      ///< |theta_c - undisturbed| at the window's end [rad]
  /// Time from the disturbance's end until the heading is back within kHeadingRecovered and
  /// stays there for the rest of the window [s]; empty if it does not recover in the window.
  std::optional<double> recovery_time;
};

/// A peak and when it happened.
struct Peak {
  double value = 0;  ///< in the quantity's unit
  double t = 0;      ///< [s]
};

struct Summary {
  std::string scenario, params;
  Model model = Model::kKinematic;
  double dt = 0;                       ///< command period [s]
  int steps = 0;                       ///< rows written minus one
  double duration = 0;                 ///< simulated time [s]
  std::optional<double> t_first_pull;  ///< first time in the pull region [s]
  std::optional<double> t_left_pull;   ///< first time a pull motion left the pull region [s]
  bool pull_throughout = false;        ///< every moving sample after t_first_pull in pull
  double max_abs_gamma_err = 0;        ///< over samples in the pull region [rad]
  double theta_c_initial = 0, theta_c_final = 0;    ///< [rad], unwrapped
  double max_path_error = 0, final_path_error = 0;  ///< [m]
  double min_tipover_margin = 0;                    ///< [m]
  int compensated_steps = 0;                        ///< rows in which eq. 25 was applied
  int turn_too_tight_steps = 0;                     ///< rows with a saturated gamma_goal
  int rate_limited_steps = 0;                       ///< rows whose rates a RateFilter changed
  double min_limit_scale = 1;                       ///< smallest speed-limit scaling [-]
  double max_constraint_residual = 0;               ///< max |A q_dot| over the run [m/s]
  std::optional<double> t_caster_departed;          ///< first time |beta - beta(0)| > 0.1 rad [s]
  std::vector<DisturbanceReport> disturbances;
  SourceStats source;

  // Dynamic models only.
  std::array<Peak, 3> peak_torque;  ///< max |tau| per axis: left, right, platform [N m]
  Peak peak_friction_demand;        ///< [N]
  Peak peak_traction_use;           ///< [-]
  double max_kinetic_energy = 0;    ///< [J]
  double peakWheelTorque() const { return std::max(peak_torque[0].value, peak_torque[1].value); }
};

struct SimulationResult {
  std::vector<Sample> samples;  ///< one per command period (forward: per dynamics step) + final
  Summary summary;
  std::vector<Vec2> reference;  ///< intended path of p, for plots
};

/// What a plant tells of its last step, for a row's dynamic columns.
struct PlantObservation {
  ContactForces contact{};        ///< horizontal forces, normal loads, traction use, demand
  std::array<double, 3> slip{};   ///< [m/s] of each contact point (0 for ideal constraints)
  std::array<bool, 3> lifted{};   ///< contacts off the floor
  double kinetic_energy = 0;      ///< [J]
};

/// A robot that the runner drives by its three motor torques: the forward model's Lagrangian
/// dynamics, or the ODE model of src/physics.
class Plant {
 public:
  virtual ~Plant() = default;
  /// Advances from t by h [s] with the motor torques u [N m] (left, right, platform) held; the
  /// scenario's impacts active at t act on it.
  virtual void step(double t, double h, const Vector3& u) = 0;
  virtual const Configuration& configuration() const = 0;
  virtual const Vector8& rates() const = 0;  ///< q_dot
  /// Contact forces and energy over the last step (for the row at its start).
  virtual PlantObservation lastStep() const = 0;
  /// The same for the current state with no motor torque (the final row).
  virtual PlantObservation unpowered(double t) = 0;
};

/// What a drive does between the command pipeline and the axes each period, as drive_node's
/// dynamic limiter does (oddrive simulate --dynamic-limits; drive/dynamic_limiter.h): from the
/// axis rates commanded the period before, `previous`, to the pipeline's `next` [rad/s] at c over
/// dt [s], the rates to command instead, and whether they differ.
struct FilteredRates {
  Vector3 rates = Vector3::Zero();
  bool limited = false;
};
using RateFilter = std::function<FilteredRates(const Configuration& c, const Vector3& previous,
                                               const Vector3& next, double dt)>;

/// Makes the plant of a run from its initial configuration.
using PlantFactory = std::function<std::unique_ptr<Plant>(const Scenario&, const RobotParams&,
                                                          const Configuration&)>;

/// Runs a scenario with its model; Model::kOde takes its plant from `ode` (the physics
/// library's odePlant; SimulationError without one); `filter`, when given, stands between the
/// command pipeline and the axes every period. Throws SimulationError on a non-finite command or
/// state.
SimulationResult simulate(const Scenario& sc, const RobotParams& p, const PlantFactory& ode = {},
                          const RateFilter& filter = {});

/// The summary of a run's samples (used by simulate; exposed for tests).
Summary summarize(const Scenario& sc, const RobotParams& p, const std::vector<Sample>& samples);

}  // namespace odd
