// Lagrangian dynamics with the caster (paper section 6), on the coordinates
// q = (alpha_L, alpha_R, phi, x, y, theta_p, beta, alpha_c) and the bodies of
// docs/design.md#dynamics.
#pragma once

#include <array>

#include "offset_diff_drive/kinematics.h"
#include "offset_diff_drive/small_lu.h"
#include "offset_diff_drive/stability.h"

namespace odd {

using Matrix8 = Eigen::Matrix<double, 8, 8>;

/// M(q) from the kinetic energy of chassis, wheels, platform (and payload), caster fork and
/// caster wheel. Symmetric positive definite for valid parameters.
Matrix8 massMatrix(const RobotParams& p, const Configuration& c);

/// dM/dq_k. Only k = kPhi, kThetaP and kBeta give a non-zero matrix.
Matrix8 massMatrixDerivative(const RobotParams& p, const Configuration& c, int k);

/// C(q, q_dot) by Christoffel symbols of the first kind (eq. 27); M_dot - 2 C is skew-symmetric.
Matrix8 coriolisMatrix(const RobotParams& p, const Configuration& c, const Vector8& qd);

/// The Coriolis and centrifugal forces C(q, q_dot) q_dot [N, N m], computed without forming C.
Vector8 coriolisForces(const RobotParams& p, const Configuration& c, const Vector8& qd);

/// Kinetic energy 1/2 q_dot^T M q_dot [J].
double kineticEnergy(const RobotParams& p, const Configuration& c, const Vector8& qd);

/// Viscous joint friction tau_f = -b q_dot on alpha_L, alpha_R, phi, beta, alpha_c (section 6.4).
Vector8 jointFriction(const RobotParams& p, const Vector8& qd);

/// Points of the robot an external force can act on.
enum class ForcePoint {
  kCentre,      ///< the platform axis p
  kCasterFork,  ///< the caster fork's centre of mass C + (d3/2) f
};

/// World position of a force point [m].
Vec2 forcePointPosition(const RobotParams& p, const Configuration& c, ForcePoint at);

/// Generalised force J_P^T F of a world-frame force F [N] at a point of the robot.
Vector8 generalizedForce(const RobotParams& p, const Configuration& c, ForcePoint at,
                         const Vec2& force);

/// q_ddot and the five constraint forces lambda [N] (rows of constraintMatrix: left and right
/// rolling along e1, axle lateral along e2, caster lateral along g, caster rolling along f).
struct DynamicsSolution {
  Vector8 qdd;
  Vector5 lambda;
};

/// Forward dynamics (eq. 28): M q_ddot - A^T lambda = T_u u + q_ext - C q_dot and
/// A q_ddot = -A_dot q_dot. u = motor torques (tau_L, tau_R, tau_phi) [N m]; q_ext = joint
/// friction plus external generalised forces. Throws std::invalid_argument on non-finite input.
DynamicsSolution forwardDynamics(const RobotParams& p, const Configuration& c, const Vector8& qd,
                                 const Vector3& u, const Vector8& q_ext);

struct InverseSolution {
  Vector3 u;       ///< motor torques [N m]
  Vector5 lambda;  ///< constraint forces [N]
};

/// Inverse dynamics (eq. 30): the torques and constraint forces that produce q_ddot, which must
/// satisfy the differentiated constraints (see constrainedAcceleration); throws
/// std::invalid_argument if it does not, or on non-finite input.
InverseSolution inverseDynamics(const RobotParams& p, const Configuration& c, const Vector8& qd,
                                const Vector8& qdd, const Vector8& q_ext);

/// The q_ddot whose actuated part is qdd_axes [rad/s^2] and whose passive part satisfies
/// A q_ddot + A_dot q_dot = 0.
Vector8 constrainedAcceleration(const RobotParams& p, const Configuration& c, const Vector8& qd,
                                const Vector3& qdd_axes);

/// The inverse dynamics at one state (c, q_dot, q_ext) for any number of accelerations: the
/// factorisations are made once, and each acceleration costs two solves (or, by affine(), a
/// product: DemandAt's predictions). constrainedAcceleration and inverseDynamics are its one-shot
/// forms. Throws std::invalid_argument on non-finite input.
class InverseDynamicsAt {
 public:
  InverseDynamicsAt(const RobotParams& p, const Configuration& c, const Vector8& qd,
                    const Vector8& q_ext)
      : InverseDynamicsAt(p, c, qd, q_ext, true) {}
  /// constrainedAcceleration's q_ddot of the axis accelerations [rad/s^2].
  Vector8 acceleration(const Vector3& qdd_axes) const;
  /// inverseDynamics' torques and constraint forces of q_ddot (std::invalid_argument where it
  /// violates the constraints).
  InverseSolution solve(const Vector8& qdd) const;
  /// acceleration and solve as affine maps of the axis accelerations a [rad/s^2], in one pass:
  /// q_ddot = qdd [1; a] and [u; lambda] = solution [1; a] (column 0 their value at a = 0,
  /// column 1 + i their change per rad/s^2 of axis i). Exact: both are affine in a.
  struct Affine {
    Eigen::Matrix<double, 8, 4> qdd;
    Eigen::Matrix<double, 8, 4> solution;
  };
  Affine affine() const;

 private:
  // inverseDynamics' one solve needs no accelerations: without their factorisation.
  friend InverseSolution inverseDynamics(const RobotParams&, const Configuration&, const Vector8&,
                                         const Vector8&, const Vector8&);
  InverseDynamicsAt(const RobotParams& p, const Configuration& c, const Vector8& qd,
                    const Vector8& q_ext, bool accelerations);

  Matrix8 mb_;       // the mass matrix on body rates
  Vector8 rhs0_;     // the Coriolis forces less q_ext, on body rates
  Matrix58 ab_;      // the constraints on body rates
  Matrix53 a_axes_;  // the constraints' columns of the axes (coordinates)
  Vector5 a_bias_;   // A_dot q_dot
  // eq. 30's torques and multipliers of its right-hand side r (in body rates).
  InverseSolution torquesAndMultipliers(const Vector8& r) const;
  // Its inertial part Mb T q_ddot.
  Vector8 inertial(const Vector8& qdd) const;

  // The factorisations: the constraints' columns of the passive coordinates, and the rows of
  // eq. 30 the torques do not enter (torquesAndMultipliers).
  SmallLu<5> passive_;
  SmallLu<5> multipliers_;
};

/// Forward dynamics in the constraints' null space: with q_dot = N(q) nu, nu the axis rates
/// (alpha_L, alpha_R, phi) and N = [I; J_dir], the accelerations nu_dot [rad/s^2] from
/// (N^T M N) nu_dot = N^T (T_u u + q_ext - C q_dot - M N_dot nu). The same motion as
/// forwardDynamics without the multipliers, at a fraction of the cost.
Vector3 axisAccelerations(const RobotParams& p, const Configuration& c, const Vector3& nu,
                          const Vector3& u, const Vector8& q_ext);

/// Static normal loads [N] on the left wheel, right wheel and caster from the centre of mass
/// over the support triangle; a negative load means the robot would tip.
std::array<double, 3> staticNormalLoads(const RobotParams& p, const Configuration& c);
/// The normal loads of a support: the weight shared as its zero-moment point lies in the
/// triangle (static for support(), with the load transfer of the accelerations for
/// dynamicSupport()).
std::array<double, 3> normalLoads(const RobotParams& p, const Support& s);

/// Horizontal contact forces of the ground on the robot and what they ask of friction.
struct ContactForces {
  Vec2 left, right, caster;            ///< world frame [N]
  std::array<double, 3> normal;        ///< the support's normal loads [N] (left, right, caster)
  std::array<double, 3> traction_use;  ///< |F| / (mu N) [-]; +inf where N <= 0
  double friction_demand;              ///< |F_left| + |F_right| + |F_caster| [N]
  double traction_use_max;             ///< largest of traction_use [-]
};

/// Contact forces from the multipliers, against the static normal loads. The axle's lateral
/// force is shared between the wheels in proportion to their normal loads.
ContactForces contactForces(const RobotParams& p, const Configuration& c, const Vector5& lambda);
/// The same against a support's normal loads (dynamicSupport(): with the load transfer).
ContactForces contactForces(const RobotParams& p, const Configuration& c, const Vector5& lambda,
                            const Support& sup);

/// The directions the multipliers act along at one configuration: the chassis axis e1 and its
/// left e2 (the wheels' rolling and axle forces), the caster's lateral g and its fork f.
struct ContactDirections {
  Vec2 e1, e2, g, f;
};
ContactDirections contactDirections(const Configuration& c);
/// The contact forces of the multipliers against given normal loads [N]: the one formula the
/// others use, for callers that evaluate many multipliers at one configuration.
ContactForces contactForces(const RobotParams& p, const ContactDirections& d, const Vector5& lambda,
                            const std::array<double, 3>& normal);

/// Time integrators for the forward dynamics.
enum class Integrator {
  kEuler,  ///< forward Euler, as the paper's simulations (first order)
  kRk4,    ///< classical Runge-Kutta (fourth order), the default
};

/// Advances (c, qd) by h [s] with the motor torques u held. Integrates the configuration and
/// the axis rates nu = qd.head<3>() (only those are read: the passive rates follow from the
/// constraints), q_dot = N(q) nu, so the velocity constraints hold exactly at every stage and
/// there is no drift to correct; on return qd = N(q) nu. q_ext(t, c, qd) gives friction and
/// external generalised forces; t is the step's start time [s]. Returns the full dynamics
/// (eq. 28, accelerations and constraint forces) at the start of the step.
template <typename External>
DynamicsSolution stepDynamics(const RobotParams& p, Configuration& c, Vector8& qd, const Vector3& u,
                              double t, double h, Integrator method, External&& q_ext) {
  const Vector3 nu = qd.head<3>();
  const Vector8 v1 = ratesFromAxes(p, c, nu);
  const DynamicsSolution start = forwardDynamics(p, c, v1, u, q_ext(t, c, v1));
  const Vector3 a1 = start.qdd.head<3>();
  Vector3 nu_next;
  if (method == Integrator::kEuler) {
    c.q += h * v1;
    nu_next = nu + h * a1;
  } else {
    // Stage derivative of (q, nu): (N(q) nu, nu_dot(q, nu)).
    auto stage = [&](double tt, const Vector8& q, const Vector3& n, Vector8* qdot) {
      Configuration cc;
      cc.q = q;
      *qdot = ratesFromAxes(p, cc, n);
      return axisAccelerations(p, cc, n, u, q_ext(tt, cc, *qdot));
    };
    Vector8 v2, v3, v4;
    const Vector3 a2 = stage(t + 0.5 * h, c.q + 0.5 * h * v1, nu + 0.5 * h * a1, &v2);
    const Vector3 a3 = stage(t + 0.5 * h, c.q + 0.5 * h * v2, nu + 0.5 * h * a2, &v3);
    const Vector3 a4 = stage(t + h, c.q + h * v3, nu + h * a3, &v4);
    c.q += h / 6.0 * (v1 + 2.0 * v2 + 2.0 * v3 + v4);
    nu_next = nu + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
  }
  qd = ratesFromAxes(p, c, nu_next);
  return start;
}

}  // namespace odd
