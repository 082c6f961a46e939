// The scenario runner. This model is `kinematic`: perfect velocity tracking at the
// command period (every period the task-space command, after compensation and speed limits, is
// turned into axis rates that are held for the period, as the PLC holds them).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "offset_diff_drive/compensation.h"
#include "offset_diff_drive/regions.h"
#include "offset_diff_drive/scenario.h"
#include "offset_diff_drive/strategies.h"

namespace odd {

/// Thrown when a run cannot go on (a non-finite command or state), naming the time.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One row of the trajectory: the state at t and the rates held over [t, t + dt).
struct Sample {
  double t = 0;                      ///< [s]
  Configuration q;                   ///< state at t
  Vector8 qd = Vector8::Zero();      ///< rates of q over the period
  Setpoint cmd;                      ///< command before compensation (hits included) [m/s], [rad/s]
  Vec2 v = Vec2::Zero();             ///< velocity of p after compensation and limits [m/s]
  double wp = 0;                     ///< platform rate after limits [rad/s]
  double gamma = kPi;                ///< of v [rad]; held from the last motion while stopped
  double gamma_goal = kPi;           ///< [rad]; held while stopped
  Region region = Region::kNeutral;  ///< of v; kNeutral (0) also while stopped
  bool moving = false;               ///< |v| above the minimum speed
  CompensationStatus compensation = CompensationStatus::kStopped;
  double limit_scale = 1;     ///< speed-limit scaling applied (1: none)
  double tipover_margin = 0;  ///< [m]
  double path_error = 0;      ///< [m] distance from the intended trajectory / path

  double gammaErr() const { return wrapAngle(gamma - gamma_goal); }
};

/// A heading within this of the undisturbed one counts as recovered [rad] (1 deg).
constexpr double kHeadingRecovered = kPi / 180.0;

/// What happened around one hit, from its start to the next hit's start (or the end of the run).
/// Deviations are from the undisturbed heading: theta_c when the first hit starts.
struct HitReport {
  double start = 0, duration = 0;  ///< [s]
  double max_deviation = 0;        ///< max |theta_c - undisturbed| in the window [rad]
  double final_deviation = 0;      ///< |theta_c - undisturbed| at the window's end [rad]
  /// Time from the hit's end until the heading is back within kHeadingRecovered and stays
  /// there for the rest of the window [s]; empty if it does not recover in the window.
  std::optional<double> recovery_time;
};

struct Summary {
  std::string scenario, model, params;
  double dt = 0;  ///< [s]
  int steps = 0;
  double duration = 0;                 ///< simulated time [s]
  std::optional<double> t_left_pull;   ///< first time a pull motion left the pull region [s]
  std::optional<double> t_first_pull;  ///< first time in the pull region [s]
  bool pull_throughout = false;        ///< every moving sample after t_first_pull in pull
  double max_abs_gamma_err = 0;        ///< over samples in the pull region [rad]
  double theta_c_initial = 0, theta_c_final = 0;    ///< [rad], unwrapped
  double max_path_error = 0, final_path_error = 0;  ///< [m]
  double min_tipover_margin = 0;                    ///< [m]
  int compensated_steps = 0;                        ///< periods in which eq. 25 was applied
  int turn_too_tight_steps = 0;                     ///< periods with a saturated gamma_goal
  double min_limit_scale = 1;                       ///< smallest speed-limit scaling [-]
  double max_constraint_residual = 0;               ///< max |A q_dot| over the run [m/s]
  std::vector<HitReport> hits;
  SourceStats source;
};

struct SimulationResult {
  std::vector<Sample> samples;  ///< one per period plus the final state
  Summary summary;
  std::vector<Vec2> reference;  ///< intended path of p, for plots
};

/// Runs a scenario with the kinematic model. Throws SimulationError on a non-finite command,
/// ConfigError when the scenario asks for a model this build does not have.
SimulationResult simulate(const Scenario& sc, const RobotParams& p);

/// The summary of a run's samples (used by simulate; exposed for tests).
Summary summarize(const Scenario& sc, const RobotParams& p, const std::vector<Sample>& samples);

}  // namespace odd
