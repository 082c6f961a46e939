// The controlled stop that keeps the direction of motion (docs/plc_protocol.md, "The ramp"),
// shared by the bridge's stops and the PLC's own TIMEOUT stop.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

namespace odd::link {

/// One period of the ramp: scales the three axis rates [rad/s] by one common factor so that the
/// fastest falls by `step` [rad/s] (deceleration x period), all reaching zero together; the
/// ratio of the axes, hence the robot's direction of motion, is kept. Returns false (and leaves
/// the rates alone) when they are already zero.
inline bool rampTowardsZero(std::array<double, 3>& rates, double step) {
  const double fastest =
      std::max({std::abs(rates[0]), std::abs(rates[1]), std::abs(rates[2])});
  if (fastest == 0.0) return false;
  const double factor = fastest <= step ? 0.0 : (fastest - step) / fastest;
  for (double& r : rates) r *= factor;
  return true;
}

}  // namespace odd::link
