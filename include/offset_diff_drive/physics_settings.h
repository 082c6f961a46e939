// The settings of the physics stand-in (docs/physics.md) as plain data, so that scenarios and
// physics_node can carry them without ODE: the step, the ground contact's stiffness, damping and
// friction, floor patches of other friction, and the health limits.
#pragma once

#include <vector>

#include "offset_diff_drive/params.h"

namespace odd {

/// A region of the floor (axis-aligned, world frame [m]) with its own friction coefficients.
struct FrictionPatch {
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;  ///< [m]
  double mu_rolling = 0.8, mu_lateral = 0.8;          ///< [-]
  bool contains(double x, double y) const {
    return x >= x_min && x <= x_max && y >= y_min && y <= y_max;
  }
};

struct PhysicsSettings {
  double step = 0.001;  ///< [s] of dWorldStep (the scenario runner uses its dynamics_dt)
  /// Ground contact as a spring and damper per wheel, turned into ODE's ERP and CFM for the
  /// step: ERP = h k / (h k + c), CFM = 1 / (h k + c).
  double contact_stiffness = 1.0e7;  ///< k [N/m]: 0.04 mm under a wheel of otbot1 at rest
  double contact_damping = 4.0e4;    ///< c [N s/m]: about critical for a third of otbot1
  /// Coulomb friction along the wheel's rolling direction and across it (a friction pyramid);
  /// negative: the parameter set's mu.
  double mu_rolling = -1.0, mu_lateral = -1.0;
  /// The tyres' slip compliance [m/s per N]: below the friction limit a contact slips at this
  /// times its force, along and across (ODE's force-dependent slip). Besides being what tyres
  /// do, it makes the two wheels' lateral rows on one rigid axle determinate: without it the
  /// solver picks a corner, the wheels squeezing each other up to their friction limits.
  double tyre_slip = 1.0e-5;
  std::vector<FrictionPatch> patches;
  double max_speed = 20.0;  ///< [m/s] any body faster: the plant faults (exploding state)

  /// config::Error naming the field: a non-positive step, stiffness, damping or tyre slip, a patch
  /// with min > max or negative friction.
  void validate() const;
  /// The friction coefficients at (x, y) [m]: the first patch there, else the defaults.
  void frictionAt(const RobotParams& p, double x, double y, double* rolling, double* lateral) const;
};

}  // namespace odd
