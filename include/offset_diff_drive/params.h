// Robot parameters: geometry, mass properties and limits (docs/design.md#parameter-sets).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "offset_diff_drive/config/error.h"

namespace odd {

/// Throws config::Error "<where>: '<name>' must be finite and > 0 (>= 0), got <value>" unless the
/// value is; NaN fails both.
void requirePositive(double value, const char* where, const char* name);
void requireNonNegative(double value, const char* where, const char* name);

/// Every quantity in SI units. Frames and symbols follow docs/design.md#model-conventions.
struct RobotParams {
  std::string name;  ///< set name (file stem), for reports

  // Geometry [m]
  double R = 0;   ///< drive wheel radius
  double d1 = 0;  ///< wheel-axle midpoint W to platform axis p
  double d2 = 0;  ///< distance between the drive wheels
  double d3 = 0;  ///< caster fork length, joint C to contact K
  double d4 = 0;  ///< platform axis p to caster joint C (opposite side to the wheels)
  double Rc = 0;  ///< caster wheel radius

  // Mass properties [kg], [kg m^2], [m]
  double m_b = 0;       ///< chassis
  double I_b = 0;       ///< chassis yaw inertia about its CoM
  double x_g = 0;       ///< chassis CoM offset along e1 from p (may be negative)
  double m_w = 0;       ///< each drive wheel
  double I_w_ax = 0;    ///< drive wheel spin inertia
  double I_w_rad = 0;   ///< drive wheel yaw inertia about its centre
  double m_p = 0;       ///< platform
  double I_p = 0;       ///< platform yaw inertia about the axis
  double m_cf = 0;      ///< caster fork
  double I_cf = 0;      ///< caster fork yaw inertia about its CoM
  double m_cw = 0;      ///< caster wheel
  double I_cw_ax = 0;   ///< caster wheel spin inertia
  double I_cw_rad = 0;  ///< caster wheel yaw inertia

  // Heights above the floor [m] of the 3D model (the physics stand-in and the URDF; the paper is
  // planar and gives none): the chassis' centre of mass, the platform's, the caster fork's
  // swivel joint, the payload. The wheels' centres are at R and Rc.
  double h_chassis = 0.10;
  double h_platform = 0.30;
  double h_caster_swivel = 0.10;
  double h_payload = 0.40;

  // Payload on the platform (optional): point mass at (payload_x, payload_y) in the platform frame.
  double payload_mass = 0;  ///< [kg], >= 0
  double payload_x = 0;     ///< [m]
  double payload_y = 0;     ///< [m]

  // Limits (optional keys; defaults are conservative for otbot1-sized robots).
  double wheel_speed_max = 30.0;      ///< [rad/s] each drive wheel
  double platform_speed_max = 6.0;    ///< [rad/s] platform joint phi
  double wheel_torque_max = 40.0;     ///< [N m] each drive wheel motor
  double platform_torque_max = 20.0;  ///< [N m] platform motor
  double mu = 0.8;                    ///< [-] tyre-ground friction coefficient

  // Viscous joint friction (section 6.4) [N m s/rad]; zero, as in the paper's simulations.
  double friction_wheel = 0.0;         ///< each drive wheel axle
  double friction_platform = 0.0;      ///< platform joint phi
  double friction_caster_fork = 0.0;   ///< caster fork joint beta
  double friction_caster_wheel = 0.0;  ///< caster wheel axle alpha_c

  // Per-axis motor velocity loops of the forward model: tau = kp e + ki integral(e), saturated.
  double wheel_kp = 30.0;      ///< [N m s/rad]
  double wheel_ki = 300.0;     ///< [N m/rad]
  double platform_kp = 30.0;   ///< [N m s/rad]
  double platform_ki = 300.0;  ///< [N m/rad]

  /// Total mass including payload [kg].
  double totalMass() const;
  /// The platform's inertia about its axis [kg m^2]: I_p and the payload's m (x^2 + y^2).
  double platformInertia() const;

  /// Checks every value; throws config::Error naming the first bad key and its value.
  void validate() const;
  /// This set carrying a payload of mass [kg] at (x, y) [m] in the platform frame, its centre of
  /// mass height [m] above the floor; validated (config::Error naming the key).
  RobotParams withPayload(double mass, double x, double y, double height) const;
};

/// Loads a parameter set from YAML (keys exactly as the members above). Unknown keys, missing
/// required keys, non-numeric, non-finite or out-of-range values throw config::Error naming the
/// file, the key and the value.
RobotParams loadParams(const std::string& path);

/// Every key of the set with its value, in loadParams' order: written out at full precision, a
/// file loadParams reads back to the same set (the scenario's robot with its payload, for the
/// closed loop's nodes: `oddrive nodes`).
std::vector<std::pair<std::string, double>> paramValues(const RobotParams& p);

}  // namespace odd
