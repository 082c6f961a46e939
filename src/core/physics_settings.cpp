#include "offset_diff_drive/physics_settings.h"

#include <cmath>
#include <string>

namespace odd {

void PhysicsSettings::validate() const {
  requirePositive(step, "physics", "step");
  requirePositive(contact_stiffness, "physics", "contact_stiffness");
  requirePositive(contact_damping, "physics", "contact_damping");
  requirePositive(max_speed, "physics", "max_speed");
  requirePositive(tyre_slip, "physics", "tyre_slip");
  for (size_t i = 0; i < patches.size(); ++i) {
    const FrictionPatch& f = patches[i];
    const std::string where = "physics patch " + std::to_string(i);
    if (!(f.x_min <= f.x_max && f.y_min <= f.y_max)) {
      throw config::Error(where + ": needs x_min <= x_max and y_min <= y_max");
    }
    requireNonNegative(f.mu_rolling, where.c_str(), "mu_rolling");
    requireNonNegative(f.mu_lateral, where.c_str(), "mu_lateral");
  }
  if (!std::isfinite(mu_rolling) || !std::isfinite(mu_lateral)) {
    throw config::Error("physics: 'mu_rolling' and 'mu_lateral' must be finite");
  }
}

void PhysicsSettings::frictionAt(const RobotParams& p, double x, double y, double* rolling,
                                 double* lateral) const {
  for (const FrictionPatch& f : patches) {
    if (f.contains(x, y)) {
      *rolling = f.mu_rolling;
      *lateral = f.mu_lateral;
      return;
    }
  }
  *rolling = mu_rolling >= 0 ? mu_rolling : p.mu;
  *lateral = mu_lateral >= 0 ? mu_lateral : p.mu;
}

}  // namespace odd
