#include "offset_diff_drive/dynamics.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "offset_diff_drive/stability.h"

namespace odd {
namespace {

// The kinetic energy is simplest in the body rates u = (x_dot, y_dot, w_c, w_f, w_p, alpha_L_dot,
// alpha_R_dot, alpha_c_dot): w_c = theta_c_dot (chassis and drive wheels' yaw), w_f =
// theta_c_dot + beta_dot (caster fork and wheel), w_p = theta_p_dot (platform). u = T q_dot with
// T constant, so M = T^T Mb T and dM/dq = T^T (dMb/dq) T.
enum BodyRate : int { kUx = 0, kUy, kWc, kWf, kWp, kUl, kUr, kUc };
using Matrix8 = Eigen::Matrix<double, 8, 8>;

const Matrix8& bodyRateMap() {
  static const Matrix8 t = [] {
    Matrix8 m = Matrix8::Zero();
    m(kUx, kX) = 1;
    m(kUy, kY) = 1;
    m(kWc, kThetaP) = 1;
    m(kWc, kPhi) = -1;
    m(kWf, kThetaP) = 1;
    m(kWf, kPhi) = -1;
    m(kWf, kBeta) = 1;
    m(kWp, kThetaP) = 1;
    m(kUl, kAlphaL) = 1;
    m(kUr, kAlphaR) = 1;
    m(kUc, kAlphaC) = 1;
    return m;
  }();
  return t;
}

// Mass moments that do not depend on the configuration.
struct Moments {
  double m_tot;  // total mass [kg]
  double mu;     // first moment of the chassis group along e1 about p, with the caster's C [kg m]
  double s1;     // first moment of the caster fork and wheel along f about C [kg m]
  double jc;     // yaw inertia of everything turning with the chassis, about p [kg m^2]
  double jf;     // yaw inertia of fork and caster wheel about C [kg m^2]
};

Moments moments(const RobotParams& p) {
  const double mk = p.m_cf + p.m_cw;
  Moments m;
  m.m_tot = p.totalMass();
  // Chassis CoM at x_g e1, wheels at -d1 e1 +- (d2/2) e2, fork joint at d4 e1.
  m.mu = p.m_b * p.x_g - 2.0 * p.m_w * p.d1 + mk * p.d4;
  m.s1 = p.m_cf * 0.5 * p.d3 + p.m_cw * p.d3;
  m.jc = p.I_b + p.m_b * p.x_g * p.x_g +
         2.0 * (p.I_w_rad + p.m_w * (p.d1 * p.d1 + 0.25 * p.d2 * p.d2)) + mk * p.d4 * p.d4;
  m.jf = p.I_cf + p.I_cw_rad + p.m_cf * 0.25 * p.d3 * p.d3 + p.m_cw * p.d3 * p.d3;
  return m;
}

// Payload position relative to p, world frame [m].
Vec2 payloadOffset(const RobotParams& p, const Configuration& c) {
  return rotate(Vec2(p.payload_x, p.payload_y), c.q[kThetaP]);
}

void setSym(Matrix8& m, int i, int j, double v) {
  m(i, j) = v;
  m(j, i) = v;
}

void setColumn2(Matrix8& m, int j, const Vec2& v) {
  setSym(m, kUx, j, v.x());
  setSym(m, kUy, j, v.y());
}

// Mb: every body's velocity is p_dot plus rotations about p (chassis group, platform), about C
// (caster group, whose joint C = p + d4 e1 moves with the chassis):
//   T = 1/2 m_tot |p_dot|^2 + w_c p_dot.(mu e2) + w_f p_dot.(s1 g) + w_p p_dot.(m_pl perp(r))
//     + 1/2 jc w_c^2 + 1/2 jf w_f^2 + s1 d4 sin(beta) w_c w_f + 1/2 (I_p + m_pl r^2) w_p^2
//     + 1/2 I_w_ax (alpha_L_dot^2 + alpha_R_dot^2) + 1/2 I_cw_ax alpha_c_dot^2.
Matrix8 bodyMassMatrix(const RobotParams& p, const Configuration& c) {
  const Moments m = moments(p);
  const double tc = c.thetaC(), b = c.beta();
  const Vec2 e2 = perp(chassisAxis(tc)), g = casterLateral(tc, b);
  const Vec2 r = payloadOffset(p, c);
  Matrix8 mb = Matrix8::Zero();
  mb(kUx, kUx) = mb(kUy, kUy) = m.m_tot;
  setColumn2(mb, kWc, m.mu * e2);
  setColumn2(mb, kWf, m.s1 * g);
  setColumn2(mb, kWp, p.payload_mass * perp(r));
  mb(kWc, kWc) = m.jc;
  mb(kWf, kWf) = m.jf;
  setSym(mb, kWc, kWf, m.s1 * p.d4 * std::sin(b));
  mb(kWp, kWp) = p.I_p + p.payload_mass * r.squaredNorm();
  mb(kUl, kUl) = mb(kUr, kUr) = p.I_w_ax;
  mb(kUc, kUc) = p.I_cw_ax;
  return mb;
}

// dMb/dtheta_c (e2 -> -e1, g -> -f), dMb/dbeta (g -> -f, sin -> cos) and dMb/dtheta_p through
// the payload alone (perp(r) -> -r).
Matrix8 bodyMassDerivative(const RobotParams& p, const Configuration& c, int which) {
  const Moments m = moments(p);
  const double tc = c.thetaC(), b = c.beta();
  const Vec2 e1 = chassisAxis(tc), f = -perp(casterLateral(tc, b));
  Matrix8 d = Matrix8::Zero();
  if (which == 0) {  // theta_c
    setColumn2(d, kWc, -m.mu * e1);
    setColumn2(d, kWf, -m.s1 * f);
  } else if (which == 1) {  // beta
    setColumn2(d, kWf, -m.s1 * f);
    setSym(d, kWc, kWf, m.s1 * p.d4 * std::cos(b));
  } else {  // theta_p, payload
    setColumn2(d, kWp, -p.payload_mass * payloadOffset(p, c));
  }
  return d;
}

Matrix8 toCoordinates(const Matrix8& body) {
  const Matrix8& t = bodyRateMap();
  return t.transpose() * body * t;
}

void requireFinite(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string(what) + ": non-finite input");
}

}  // namespace

Matrix8 massMatrix(const RobotParams& p, const Configuration& c) {
  return toCoordinates(bodyMassMatrix(p, c));
}

Matrix8 massMatrixDerivative(const RobotParams& p, const Configuration& c, int k) {
  // theta_c = theta_p - phi.
  switch (k) {
    case kPhi: return -toCoordinates(bodyMassDerivative(p, c, 0));
    case kThetaP:
      return toCoordinates(bodyMassDerivative(p, c, 0) + bodyMassDerivative(p, c, 2));
    case kBeta: return toCoordinates(bodyMassDerivative(p, c, 1));
    default: return Matrix8::Zero();
  }
}

Matrix8 coriolisMatrix(const RobotParams& p, const Configuration& c, const Vector8& qd) {
  // C_ij = sum_k G_ijk qd_k, G_ijk = (d_k M_ij + d_j M_ik - d_i M_jk) / 2, with d_k M non-zero
  // only for k in {phi, theta_p, beta}: C = M_dot / 2 + (columns j: d_j M qd / 2)
  // - (rows i: (d_i M qd)^T / 2).
  Matrix8 cm = Matrix8::Zero();
  for (int k : {kPhi, kThetaP, kBeta}) {
    const Matrix8 dm = massMatrixDerivative(p, c, k);
    const Vector8 dmq = dm * qd;
    cm += 0.5 * qd[k] * dm;
    cm.col(k) += 0.5 * dmq;
    cm.row(k) -= 0.5 * dmq.transpose();
  }
  return cm;
}

double kineticEnergy(const RobotParams& p, const Configuration& c, const Vector8& qd) {
  const Vector8 u = bodyRateMap() * qd;
  return 0.5 * u.dot(bodyMassMatrix(p, c) * u);
}

Vector8 jointFriction(const RobotParams& p, const Vector8& qd) {
  Vector8 f = Vector8::Zero();
  f[kAlphaL] = -p.friction_wheel * qd[kAlphaL];
  f[kAlphaR] = -p.friction_wheel * qd[kAlphaR];
  f[kPhi] = -p.friction_platform * qd[kPhi];
  f[kBeta] = -p.friction_caster_fork * qd[kBeta];
  f[kAlphaC] = -p.friction_caster_wheel * qd[kAlphaC];
  return f;
}

Vec2 forcePointPosition(const RobotParams& p, const Configuration& c, ForcePoint at) {
  const BodyPoints b = bodyPoints(p, c);
  return at == ForcePoint::kCentre ? b.p : 0.5 * (b.caster_joint + b.caster_contact);
}

Vector8 generalizedForce(const RobotParams& p, const Configuration& c, ForcePoint at,
                         const Vec2& force) {
  Vector8 qb = Vector8::Zero();  // in body rates
  qb[kUx] = force.x();
  qb[kUy] = force.y();
  if (at == ForcePoint::kCasterFork) {
    // v = p_dot + w_c d4 e2 + w_f (d3/2) g.
    const double tc = c.thetaC();
    qb[kWc] = force.dot(p.d4 * perp(chassisAxis(tc)));
    qb[kWf] = force.dot(0.5 * p.d3 * casterLateral(tc, c.beta()));
  }
  return bodyRateMap().transpose() * qb;
}

DynamicsSolution forwardDynamics(const RobotParams& p, const Configuration& c, const Vector8& qd,
                                 const Vector3& u, const Vector8& q_ext) {
  requireFinite(c.q.allFinite() && qd.allFinite() && u.allFinite() && q_ext.allFinite(),
                "forwardDynamics");
  const Matrix8 m = massMatrix(p, c);
  const Matrix58 a = constraintMatrix(p, c);
  Vector8 rhs = q_ext - coriolisMatrix(p, c, qd) * qd;
  rhs.head<3>() += u;  // T_u u
  // Schur complement on the constraint forces: A M^-1 A^T lambda = -A_dot qd - A M^-1 rhs.
  const Eigen::LLT<Matrix8> llt(m);
  const Eigen::Matrix<double, 8, 5> x = llt.solve(a.transpose());
  const Vector8 y = llt.solve(rhs);
  const Eigen::Matrix<double, 5, 5> s = a * x;
  DynamicsSolution out;
  out.lambda = s.llt().solve(-constraintBias(p, c, qd) - a * y);
  out.qdd = y + x * out.lambda;
  return out;
}

InverseSolution inverseDynamics(const RobotParams& p, const Configuration& c, const Vector8& qd,
                                const Vector8& qdd, const Vector8& q_ext) {
  requireFinite(c.q.allFinite() && qd.allFinite() && qdd.allFinite() && q_ext.allFinite(),
                "inverseDynamics");
  const Matrix58 a = constraintMatrix(p, c);
  const Vector5 residual = a * qdd + constraintBias(p, c, qd);
  const double scale = 1.0 + (a.cwiseAbs() * qdd.cwiseAbs()).maxCoeff();
  if (!(residual.cwiseAbs().maxCoeff() <= 1e-8 * scale)) {
    throw std::invalid_argument("inverseDynamics: q_ddot violates the constraints");
  }
  // [T_u A^T] [u; lambda] = M q_ddot + C q_dot - q_ext (eq. 30, multipliers kept).
  Matrix8 k = Matrix8::Zero();
  k.block<3, 3>(0, 0).setIdentity();
  k.block<8, 5>(0, 3) = a.transpose();
  const Vector8 rhs = massMatrix(p, c) * qdd + coriolisMatrix(p, c, qd) * qd - q_ext;
  const Vector8 sol = k.partialPivLu().solve(rhs);
  return {sol.head<3>(), sol.tail<5>()};
}

Vector8 constrainedAcceleration(const RobotParams& p, const Configuration& c, const Vector8& qd,
                                const Vector3& qdd_axes) {
  const Matrix58 a = constraintMatrix(p, c);
  const Eigen::Matrix<double, 5, 5> ap = a.rightCols<5>();
  const Vector5 rhs = -constraintBias(p, c, qd) - a.leftCols<3>() * qdd_axes;
  Vector8 qdd;
  qdd << qdd_axes, ap.partialPivLu().solve(rhs);
  return qdd;
}

Vector8 projectVelocity(const RobotParams& p, const Configuration& c, const Vector8& qd) {
  const Matrix58 a = constraintMatrix(p, c);
  const Eigen::LLT<Matrix8> llt(massMatrix(p, c));
  const Eigen::Matrix<double, 8, 5> x = llt.solve(a.transpose());
  const Eigen::Matrix<double, 5, 5> s = a * x;
  return qd - x * s.llt().solve(a * qd);
}

std::array<double, 3> staticNormalLoads(const RobotParams& p, const Configuration& c) {
  const std::array<Vec2, 3> t = supportTriangle(p, c);
  const Vec2 g = centreOfMass(p, c);
  const double area = cross(t[1] - t[0], t[2] - t[0]);
  const double weight = p.totalMass() * kGravity;
  // Barycentric coordinates of the centre of mass: the static load shares of the contacts.
  return {weight * cross(t[1] - g, t[2] - g) / area, weight * cross(t[2] - g, t[0] - g) / area,
          weight * cross(t[0] - g, t[1] - g) / area};
}

ContactForces contactForces(const RobotParams& p, const Configuration& c, const Vector5& lambda) {
  const double tc = c.thetaC(), b = c.beta();
  const Vec2 e1 = chassisAxis(tc), e2 = perp(e1);
  const Vec2 g = casterLateral(tc, b), f = -perp(g);
  ContactForces out;
  out.normal = staticNormalLoads(p, c);
  const double nl = std::max(out.normal[0], 0.0), nr = std::max(out.normal[1], 0.0);
  const double share_l = nl + nr > 0.0 ? nl / (nl + nr) : 0.5;
  out.left = lambda[0] * e1 + share_l * lambda[2] * e2;
  out.right = lambda[1] * e1 + (1.0 - share_l) * lambda[2] * e2;
  out.caster = lambda[3] * g + lambda[4] * f;
  const std::array<double, 3> mag = {out.left.norm(), out.right.norm(), out.caster.norm()};
  out.friction_demand = mag[0] + mag[1] + mag[2];
  out.traction_use_max = 0.0;
  for (int i = 0; i < 3; ++i) {
    out.traction_use[i] = out.normal[i] > 0.0 ? mag[i] / (p.mu * out.normal[i])
                                              : std::numeric_limits<double>::infinity();
    out.traction_use_max = std::max(out.traction_use_max, out.traction_use[i]);
  }
  return out;
}

}  // namespace odd
