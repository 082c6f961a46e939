#include "offset_diff_drive/axis_loops.h"

#include <algorithm>

namespace odd {

Vector3 AxisLoops::torque(const RobotParams& p, const Vector3& error, double h) {
  const Vector3 kp(p.wheel_kp, p.wheel_kp, p.platform_kp);
  const Vector3 ki(p.wheel_ki, p.wheel_ki, p.platform_ki);
  const Vector3 limit(p.wheel_torque_max, p.wheel_torque_max, p.platform_torque_max);
  Vector3 tau;
  for (int i = 0; i < 3; ++i) {
    const double raw = kp[i] * error[i] + ki[i] * (integral_[i] + error[i] * h);
    tau[i] = std::clamp(raw, -limit[i], limit[i]);
    if (tau[i] == raw || raw * error[i] < 0.0) integral_[i] += error[i] * h;
  }
  return tau;
}

}  // namespace odd
