// Push / pull / neutral regions of the velocity and the chassis' drift (paper section 4).
#pragma once

#include <optional>

#include "offset_diff_drive/angles.h"

namespace odd {

/// Below this speed [m/s] the direction of motion, and so gamma, is undefined.
constexpr double kMinSpeed = 1e-9;

/// Region of a velocity relative to the chassis. Values are the CSV codes.
enum class Region : int { kPull = -1, kNeutral = 0, kPush = 1 };

/// gamma: the angle from the chassis axis e1 to the velocity v of p [rad], in (-pi, pi].
/// Empty when |v| < min_speed (no direction of motion).
std::optional<double> velocityAngle(double theta_c, const Vec2& v, double min_speed = kMinSpeed);

/// Push if cos(gamma) > tol, pull if cos(gamma) < -tol, neutral otherwise (eq. 17).
/// tol must be in [0, 1).
Region classify(double gamma, double tol = 1e-9);

/// Chassis turn rate theta_c_dot [rad/s] while p moves at speed c [m/s] at angle gamma.
double chassisTurnRate(double d1, double c, double gamma);

/// Eq. 20: gamma_dot [rad/s] when the velocity keeps a fixed direction in the world.
double gammaRate(double d1, double c, double gamma);

/// Eq. 21: signed turn radius of the chassis per distance travelled [m], -d1 / sin(gamma);
/// +-infinity at pure push and pure pull (sin(gamma) = 0). Independent of the speed.
double turnRadius(double d1, double gamma);

}  // namespace odd
