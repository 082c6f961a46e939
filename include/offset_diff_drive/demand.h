// What a motion asks of the robot at one instant, by the inverse dynamics with rigid contacts:
// the motors' torques, each contact's friction against mu times its normal load (with the load
// transfer of the accelerations) and the dynamic tip-over margin of the zero-moment point; and
// the bounds a drive keeps on them. drive_node's dynamic limiter (drive/dynamic_limiter.h) and
// the planner's speed profiles (path_dynamics.h) keep the same bounds
// (docs/model.md#the-dynamic-limiter).
#pragma once

#include <array>
#include <limits>
#include <optional>
#include <string>

#include "offset_diff_drive/dynamics.h"
#include "offset_diff_drive/stability.h"

namespace odd {

/// The bounds on a motion's demand (drive_node's and planner_node's dynamic_* parameters).
struct DynamicBounds {
  bool enabled = false;          ///< dynamic_limits
  double torque_fraction = 0.9;  ///< [-] of wheel_torque_max and platform_torque_max, (0, 1]
  double traction_use = 0.8;     ///< [-] of each contact's mu N, (0, 1]
  double margin = 0.02;          ///< [m] dynamic tip-over margin kept, [0, 0.5]
  /// config::Error naming the parameter and `owner` (the node whose parameter it is).
  void validate(const std::string& owner = "drive") const;

  /// The torque bound of each motor [N m]: torque_fraction of motorTorqueLimits(p).
  Vector3 torqueMax(const RobotParams& p) const;
  /// The margin kept at configuration c [m]: `margin`, or the static margin less a nanometre
  /// (rounding) where that is smaller: a robot loaded beyond the bound at rest may still move
  /// where that does not lessen its margin. (A micrometre let it creep towards the edge: each
  /// period's look-ahead lessened the margin by less than that.)
  double marginBound(const RobotParams& p, const Configuration& c) const;
};

/// The motors' torque limits [N m]: left wheel, right wheel, platform (the parameter set's).
Vector3 motorTorqueLimits(const RobotParams& p);

/// What a motion asks of the robot at one instant (rigid contacts, docs/model.md).
struct DynamicDemand {
  Vector3 torque = Vector3::Zero();      ///< [N m] left wheel, right wheel, platform
  std::array<double, 3> normal{};        ///< [N] left, right, caster, with the load transfer
  std::array<double, 3> traction_use{};  ///< [-] |F| / (mu N) per contact (+inf where N <= 0)
  double traction_use_max = 0.0;         ///< [-]
  /// [m] dynamic tip-over margin (of the zero-moment point); NaN until predicted
  double margin = std::numeric_limits<double>::quiet_NaN();
  /// [m] zero-moment point, in the frame of c (odom) and in the platform's (base_link)
  Vec2 zmp = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
  Vec2 zmp_base = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
};

/// Which of the bounds a demand crosses.
enum class DemandBound { kNone, kTorque, kTraction, kTipover };

/// The robot at configuration c moving at axis rates nu [rad/s] (the parameter set's joint
/// friction), whose demand is predicted for any number of axis accelerations with one
/// factorisation of the dynamics (InverseDynamicsAt). Keeps a reference to p, which must outlive
/// it. Throws std::invalid_argument on non-finite input.
class DemandAt {
 public:
  /// How the predictions are made. kMany: the constructor takes their affine maps
  /// (InverseDynamicsAt::affine, dynamicSupportMap), which cost about three predictions of kOne,
  /// and each prediction is then three small products (the limiter's state, with up to a dozen).
  /// kOne: each prediction solves the dynamics (the limiter's look-ahead, the planner's points:
  /// one to three; BM_DemandAt).
  enum class Predictions { kMany, kOne };
  DemandAt(const RobotParams& p, const Configuration& c, const Vector3& nu,
           Predictions how = Predictions::kMany);

  /// The inverse dynamics of one acceleration: torques, multipliers and the zero-moment point,
  /// each affine in the axis accelerations [rad/s^2] (std::invalid_argument where not finite).
  struct Prediction {
    Vector3 u;
    Vector5 lambda;
    Support support;
  };
  Prediction predict(const Vector3& axis_accel) const;
  Vector3 torques(const Vector3& axis_accel) const;  ///< predict's u alone [N m]
  DynamicDemand demand(const Prediction& x) const;
  DynamicDemand demand(const Vector3& axis_accel) const { return demand(predict(axis_accel)); }
  /// x0 + s (x1 - x0): the prediction of the acceleration between theirs, exactly.
  static Prediction blend(const Prediction& x0, const Prediction& x1, double s);

  /// b.marginBound at c (the static margin computed once, when first needed).
  double marginBound(const DynamicBounds& b) const;
  /// The first bound of b the demand crosses: a torque, the margin, then traction (a lifted
  /// wheel has no friction to keep: the margin says whether the robot may be there).
  DemandBound crossed(const DynamicDemand& d, const DynamicBounds& b) const;

  /// The largest share s in [0, 1] of the step from the acceleration of `from` (which keeps b)
  /// to that of `to` whose demand keeps b, and the bound that decided (kNone when s = 1): in
  /// closed form for the torques and the edges' distances (affine in s), by the Illinois method
  /// to 1e-6 for traction (the normal loads move with s; the largest where traction use is
  /// quasi-convex in s, as the caster's is).
  struct Share {
    double s = 1.0;
    DemandBound acting = DemandBound::kNone;
  };
  Share largestShare(const Prediction& from, const Prediction& to, const DynamicBounds& b) const;

  const Configuration& configuration() const { return c_; }
  const Vector8& rates() const { return qd_; }  ///< q_dot of nu

 private:
  const RobotParams& p_;
  Configuration c_;
  Vector8 qd_;
  ContactDirections dirs_;
  std::optional<InverseDynamicsAt> dynamics_;  // kOne's
  // kMany's: the prediction of zero axis accelerations and the change per rad/s^2 of each axis
  // (rows u (3), lambda (5), zmp (2)).
  Prediction zero_;
  Eigen::Matrix<double, 10, 3> slope_;
  mutable double static_margin_ = std::numeric_limits<double>::quiet_NaN();
};

/// The demand of the axis accelerations [rad/s^2] from the axis rates nu [rad/s] at c.
/// Throws std::invalid_argument on non-finite input.
DynamicDemand predictDemand(const RobotParams& p, const Configuration& c, const Vector3& nu,
                            const Vector3& axis_accel);

/// The largest s in [0, hi] with v0 + s (v1 - v0) <= bound, given v0 <= bound.
double affineUpTo(double v0, double v1, double bound, double hi);

}  // namespace odd
