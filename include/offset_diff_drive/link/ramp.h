// The rate changes of the link (docs/plc_protocol.md, "The ramp" and "The resume ramp"): the
// controlled stop that keeps the direction of motion, shared by the bridge's stops and the PLC's
// own TIMEOUT stop, and the bounded approach to a command.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

namespace odd::link {

/// The largest |rate| of the three [rad/s].
inline double fastest(const std::array<double, 3>& rates) {
  return std::max({std::abs(rates[0]), std::abs(rates[1]), std::abs(rates[2])});
}

/// One period of the ramp: scales the three axis rates [rad/s] by one common factor so that the
/// fastest falls by `step` [rad/s] (deceleration x elapsed time), all reaching zero together;
/// the ratio of the axes, hence the robot's direction of motion, is kept. At zero the rates are
/// +0.0 exactly (never -0.0). Returns false (and leaves the rates alone) when they are already
/// zero.
inline bool rampTowardsZero(std::array<double, 3>& rates, double step) {
  const double top = fastest(rates);
  if (top == 0.0) {
    rates = {};
    return false;
  }
  if (top <= step) {
    rates = {};
  } else {
    for (double& r : rates) r *= (top - step) / top;
  }
  return true;
}

/// One period of a bounded approach: moves rates towards target along the straight line between
/// them, scaled by one factor so that the axis changing most changes by at most `step` [rad/s];
/// within a step it becomes target exactly. Returns true when rates == target afterwards.
inline bool approach(std::array<double, 3>& rates, const std::array<double, 3>& target,
                     double step) {
  const std::array<double, 3> d{target[0] - rates[0], target[1] - rates[1], target[2] - rates[2]};
  const double top = fastest(d);
  if (top <= step) {
    rates = target;
    return true;
  }
  for (int i = 0; i < 3; ++i) rates[i] += d[i] * (step / top);
  return false;
}

}  // namespace odd::link
