// The dynamic limiter, after the kinematic one (axis_limiter.h): each period it predicts with the
// inverse dynamics what the step from the previous axis rates to the limited ones asks of the
// motors, of friction and of the support (normal loads and tip-over margin with the load transfer
// of the accelerations), and scales the step by one factor where a bound would be crossed: the
// direction of motion is kept wherever the kinematic limiter keeps it (both rates on one ray),
// and a turn towards a new direction is slowed (docs/model.md#the-dynamic-limiter).
#pragma once

#include <limits>

#include "offset_diff_drive/demand.h"
#include "offset_diff_drive/drive/axis_limiter.h"
#include "offset_diff_drive/simulation.h"

namespace odd::drive {

/// The deceleration [rad/s^2] per axis the robot at c moving at axis rates nu [rad/s] can brake
/// with along the direction of the axis rates `along` (a ramp of the rates `along` to rest):
/// accel_max, scaled down by the share the motors' torque bound allows (by the inverse dynamics
/// at c and nu; at least 5 % of it).
Vector3 brakingDeceleration(const RobotParams& p, const Configuration& c, const Vector3& nu,
                            const Vector3& along, const Vector3& accel_max, const DynamicBounds& b);

/// The static tip-over margin [m] where the robot would come to rest holding the axis rates
/// [rad/s] for a period dt [s], then braking at `braking` [rad/s^2] per axis along their
/// direction (the ramp of the slowest axis; the coordinates moved at half their rates meanwhile).
double stoppingMargin(const RobotParams& p, const Configuration& c, const Vector3& rates,
                      const Vector3& braking, double dt);

/// What the PLC measured in its last feedback: the motors' torques [N m], its velocity loops'
/// output (left wheel, right wheel, platform).
struct DriveFeedback {
  Vector3 torque = Vector3::Zero();
};

struct DynamicLimited {
  Vector3 rates = Vector3::Zero();  ///< the axis rates to command [rad/s]
  /// rates = previous + scale (limited - previous): 1 when no bound acts, 0 while slowing (the
  /// step is replaced then).
  double scale = 1.0;
  bool limited = false;         ///< a bound acted
  Bound acting = Bound::kNone;  ///< kTorque, kTraction or kTipover (kNone when none acted)
  /// Holding the rates already crosses a bound (the speed is the cause: centripetal and Coriolis
  /// terms in a turn, a payload high up): the speed comes down at the axes' deceleration, in
  /// the command's direction.
  bool slowing = false;
  /// Slowing because holding the rates for the look-ahead would cross `acting` where they lead
  /// (holding them now does not yet).
  bool ahead = false;
  DynamicDemand demand;  ///< of the rates returned
  /// [m] the static tip-over margin where the robot would come to rest, braking from the rates
  /// returned at the axes' deceleration (kept at the margin bound too); NaN until predicted
  double stop_margin = std::numeric_limits<double>::quiet_NaN();
};

/// Limits the step from `previous` to `limited` axis rates [rad/s] over dt [s] at configuration
/// c (the odometry's estimate) so that the predicted demand keeps the bounds, and so that
/// braking from the new rates (brakingDeceleration of accel_max [rad/s^2] along `limited`, or
/// along `previous` when that is zero, from the state at `previous`) would end with the static
/// margin kept (looking ahead: a payload turned towards an edge stops in time): a scale in
/// [0, 1] of the step that does (the largest for the torques and the margins, to 1e-6 for the
/// margin at rest; for traction one that keeps it, found by the Illinois method), the step
/// unchanged (scale 1, the same numbers) when it keeps them already. When even scale 0 does not,
/// the speed comes down at brakingDeceleration along `previous` in the direction of `limited`
/// (slowing: `limited` scaled to a time to rest one period shorter than `previous`'s, or
/// `limited` where that slows faster, the step at most accel_max; the braking itself is not
/// limited). With a lookahead [s] > 0 (drive_node's, where its kinematic limits held the axes
/// back, so that their rates change slowly: the runner's pipeline has no such limits and passes
/// 0), it slows down too where holding `previous` that long would cross a bound at the
/// configuration it leads to (c moved by their coordinate rates; `ahead`) though holding them
/// now does not, and then only as fast as keeps the bounds now (the braking step's largest
/// share). With the PLC's feedback (drive_node's), the step is also held to what its velocity
/// loops will do with it: they apply the measured torques and, for the change of their target,
/// kp times it (the parameter set's wheel_kp, platform_kp; the loops' integral and the measured
/// rates as they were), u = u_measured + kp (rates - previous), and the accelerations these
/// torques produce (the forward dynamics of the prediction, u = A a + u0) must keep the bounds
/// too: the scale is the smaller of the two, where holding the command keeps them under the
/// loops (where it does not, their present error is beyond what one step can change). Every
/// prediction of a period is made at the rates `previous`, with one
/// factorisation of the dynamics at c (InverseDynamicsAt), and one at the look-ahead's
/// configuration where it is looked at. With b.enabled false
/// it predicts only: the step unchanged, its demand and the margin at rest (drive_node's
/// chassis_state with dynamic_limits off).
/// Throws std::invalid_argument on non-finite input, accel_max <= 0, dt <= 0 or lookahead < 0.
DynamicLimited limitDynamics(const RobotParams& p, const Configuration& c, const Vector3& previous,
                             const Vector3& limited, const Vector3& accel_max, double dt,
                             const DynamicBounds& b, double lookahead = 0.0,
                             const DriveFeedback* feedback = nullptr);

/// The limiter as the scenario runner's rate filter (oddrive simulate --dynamic-limits), so that
/// a run of the runner and drive_node's closed loop limit on the same terms: limitDynamics from
/// the rates of the period before, with the bounds b and accel_max [rad/s^2] as drive_node has
/// them (its parameters' defaults, or a file of them). config::Error for bounds validate() refuses.
RateFilter runnerFilter(const RobotParams& p, const DynamicBounds& b, const Vector3& accel_max);

}  // namespace odd::drive
