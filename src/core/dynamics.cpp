#include "offset_diff_drive/dynamics.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "frame.h"
#include "offset_diff_drive/stability.h"
#include "small_cholesky.h"

namespace odd {
namespace {

// The kinetic energy is simplest in the body rates u = (x_dot, y_dot, w_c, w_f, w_p, alpha_L_dot,
// alpha_R_dot, alpha_c_dot): w_c = theta_c_dot (chassis and drive wheels' yaw), w_f =
// theta_c_dot + beta_dot (caster fork and wheel), w_p = theta_p_dot (platform). u = T q_dot with
// T constant, so M = T^T Mb T and dM/dq = T^T (dMb/dq) T.
enum BodyRate : int { kUx = 0, kUy, kWc, kWf, kWp, kUl, kUr, kUc };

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

// Payload position relative to p, world frame [m] (zero without a payload).
Vec2 payload(const RobotParams& p, const Configuration& c) {
  if (p.payload_mass == 0.0) return Vec2::Zero();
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

// The configuration-dependent part of Mb, and of each of its derivatives: the (x, y) columns
// of w_c, w_f and w_p, and the w_c-w_f coupling. Everything else in Mb is constant.
struct MassTerms {
  Vec2 wc = Vec2::Zero(), wf = Vec2::Zero(), wp = Vec2::Zero();
  double cf = 0.0;

  // The dense symmetric matrix with these entries (and nothing else).
  Matrix8 dense() const {
    Matrix8 m = Matrix8::Zero();
    setColumn2(m, kWc, wc);
    setColumn2(m, kWf, wf);
    setColumn2(m, kWp, wp);
    setSym(m, kWc, kWf, cf);
    return m;
  }
  // (dense() * u), from the non-zero entries only.
  Vector8 times(const Vector8& u) const {
    const Vec2 v(u[kUx], u[kUy]);
    Vector8 r = Vector8::Zero();
    r.head<2>() = wc * u[kWc] + wf * u[kWf] + wp * u[kWp];
    r[kWc] = wc.dot(v) + cf * u[kWf];
    r[kWf] = wf.dot(v) + cf * u[kWc];
    r[kWp] = wp.dot(v);
    return r;
  }
};

struct BodyMass {
  Vector8 diag;               // constant diagonal of Mb
  MassTerms terms;            // its configuration-dependent entries
  MassTerms d_tc, d_b, d_tp;  // dMb/dtheta_c, dMb/dbeta, dMb/dtheta_p

  Matrix8 dense() const {
    Matrix8 m = terms.dense();
    m.diagonal() = diag;
    return m;
  }
  Vector8 times(const Vector8& u) const { return diag.cwiseProduct(u) + terms.times(u); }
};

// Mb and its derivatives with respect to theta_c (e2 -> -e1, g -> -f), beta (g -> -f,
// sin -> cos) and theta_p through the payload alone (perp(r) -> -r). Every body's velocity is
// p_dot plus rotations about p (chassis group, platform) and about C (caster group, whose joint
// C = p + d4 e1 moves with the chassis):
//   T = 1/2 m_tot |p_dot|^2 + w_c p_dot.(mu e2) + w_f p_dot.(s1 g) + w_p p_dot.(m_pl perp(r))
//     + 1/2 jc w_c^2 + 1/2 jf w_f^2 + s1 d4 sin(beta) w_c w_f + 1/2 (I_p + m_pl r^2) w_p^2
//     + 1/2 I_w_ax (alpha_L_dot^2 + alpha_R_dot^2) + 1/2 I_cw_ax alpha_c_dot^2.
BodyMass bodyMass(const RobotParams& p, const Configuration& c, const Frame& fr) {
  const Moments m = moments(p);
  const Vec2 r = payload(p, c);
  BodyMass out;
  out.terms.wc = m.mu * fr.e2;
  out.terms.wf = m.s1 * fr.g;
  out.terms.wp = p.payload_mass * perp(r);
  out.terms.cf = m.s1 * p.d4 * fr.sb;
  out.diag << m.m_tot, m.m_tot, m.jc, m.jf, p.platformInertia(), p.I_w_ax, p.I_w_ax, p.I_cw_ax;
  out.d_tc.wc = -m.mu * fr.e1;
  out.d_tc.wf = -m.s1 * fr.f;
  out.d_b.wf = -m.s1 * fr.f;
  out.d_b.cf = m.s1 * p.d4 * fr.cb;
  out.d_tp.wp = -p.payload_mass * r;
  return out;
}

BodyMass bodyMass(const RobotParams& p, const Configuration& c) {
  return bodyMass(p, c, Frame::of(c));
}

Matrix8 toCoordinates(const Matrix8& body) {
  const Matrix8& t = bodyRateMap();
  return t.transpose() * body * t;
}

// T and its inverse applied without dense products. T^-1: phi_dot = w_p - w_c,
// theta_p_dot = w_p, beta_dot = w_f - w_c.
Vector8 toBodyRates(const Vector8& qd) {
  Vector8 u = qd;
  u[kUx] = qd[kX];
  u[kUy] = qd[kY];
  u[kWc] = qd[kThetaP] - qd[kPhi];
  u[kWf] = u[kWc] + qd[kBeta];
  u[kWp] = qd[kThetaP];
  u[kUl] = qd[kAlphaL];
  u[kUr] = qd[kAlphaR];
  u[kUc] = qd[kAlphaC];
  return u;
}

Vector8 fromBodyRates(const Vector8& u) {
  Vector8 qd;
  qd[kAlphaL] = u[kUl];
  qd[kAlphaR] = u[kUr];
  qd[kPhi] = u[kWp] - u[kWc];
  qd[kX] = u[kUx];
  qd[kY] = u[kUy];
  qd[kThetaP] = u[kWp];
  qd[kBeta] = u[kWf] - u[kWc];
  qd[kAlphaC] = u[kUc];
  return qd;
}

// Generalised forces: power Q . q_dot = Qb . u, so Qb = T^-T Q and Q = T^T Qb.
Vector8 forcesToBody(const Vector8& q) {
  Vector8 b;
  b[kUx] = q[kX];
  b[kUy] = q[kY];
  b[kWc] = -q[kPhi] - q[kBeta];
  b[kWf] = q[kBeta];
  b[kWp] = q[kPhi] + q[kThetaP];
  b[kUl] = q[kAlphaL];
  b[kUr] = q[kAlphaR];
  b[kUc] = q[kAlphaC];
  return b;
}

Vector8 forcesFromBody(const Vector8& b) {
  return bodyRateMap().transpose() * b;
}

// A T^-1: the constraints acting on body rates (columns for w_c, w_f, w_p from those of phi,
// theta_p and beta).
Matrix58 constraintsOnBodyRates(const Matrix58& a) {
  Matrix58 ab;
  ab.col(kUx) = a.col(kX);
  ab.col(kUy) = a.col(kY);
  ab.col(kWc) = -a.col(kPhi) - a.col(kBeta);
  ab.col(kWf) = a.col(kBeta);
  ab.col(kWp) = a.col(kPhi) + a.col(kThetaP);
  ab.col(kUl) = a.col(kAlphaL);
  ab.col(kUr) = a.col(kAlphaR);
  ab.col(kUc) = a.col(kAlphaC);
  return ab;
}

// Everything the dynamics needs at one state, in body rates.
struct BodyState {
  Matrix8 mb;      // Mb
  Vector8 u;       // body rates
  Vector8 bias;    // Coriolis forces C q_dot, in body rates (T^-T C q_dot) [N, N m]
  Matrix58 ab;     // A T^-1: constraints on body rates
  Vector5 a_bias;  // A_dot q_dot
};

// T^-T C q_dot, the Coriolis forces in body rates. C q_dot = M_dot q_dot - dT/dq; with
// M = T^T Mb T that is T^-T C q_dot = Mb_dot u - T^-T dT/dq, and Mb depends on q through
// theta_c, beta and theta_p only.
Vector8 coriolisBody(const BodyMass& m, const Vector8& u, const Vector8& qd) {
  const double wc = u[kWc], wb = qd[kBeta], wp = u[kWp];
  const Vector8 du_tc = m.d_tc.times(u), du_b = m.d_b.times(u), du_tp = m.d_tp.times(u);
  Vector8 grad = Vector8::Zero();  // dT/dq in coordinates
  grad[kPhi] = -0.5 * u.dot(du_tc);
  grad[kThetaP] = 0.5 * u.dot(du_tc + du_tp);
  grad[kBeta] = 0.5 * u.dot(du_b);
  return wc * du_tc + wb * du_b + wp * du_tp - forcesToBody(grad);
}

BodyState bodyState(const RobotParams& p, const Configuration& c, const Vector8& qd) {
  BodyState b;
  const Frame fr = Frame::of(c);
  const BodyMass m = bodyMass(p, c, fr);
  b.mb = m.dense();
  b.u = toBodyRates(qd);
  b.bias = coriolisBody(m, b.u, qd);
  b.ab = constraintsOnBodyRates(constraintMatrix(p, fr));
  b.a_bias = constraintBias(p, fr, qd);
  return b;
}

// The constrained system on body rates. Mb is block diagonal: a dense 5x5 block over
// (x, y, w_c, w_f, w_p) and the spin inertias of the three wheels, so Mb^-1 Ab^T and the Schur
// complement S = Ab Mb^-1 Ab^T need only a 5x5 factorisation.
class ConstrainedSystem {
 public:
  ConstrainedSystem(const Matrix8& mb, const Matrix58& ab) : ab_(ab) {
    if (!m5_.compute(mb.topLeftCorner<5, 5>())) {
      throw std::invalid_argument("dynamics: mass matrix not positive definite");
    }
    spin_ = mb.diagonal().tail<3>();
    // With M5 = L L^T: W = L^-1 A5^T, so A5 M5^-1 A5^T = W^T W (forward substitutions only).
    w_ = ab.leftCols<5>().transpose();
    m5_.forwardInPlace(w_);
    for (int i = 0; i < 3; ++i) xs_.row(i) = ab.col(5 + i).transpose() * (1.0 / spin_[i]);
    // S = W^T W + A3 D^-1 A3^T, lower triangle only (all SmallCholesky reads).
    Eigen::Matrix<double, 5, 5> s;
    for (int i = 0; i < 5; ++i) {
      for (int j = 0; j <= i; ++j) {
        double v = 0.0;
        for (int k = 0; k < 5; ++k) v += w_(k, i) * w_(k, j);
        for (int m = 0; m < 3; ++m) v += ab(i, 5 + m) * xs_(m, j);
        s(i, j) = v;
      }
    }
    if (!s_.compute(s)) {
      throw std::invalid_argument("dynamics: singular constraints");
    }
  }

  /// Mb^-1 v.
  Vector8 massSolve(const Vector8& v) const {
    Vector8 out;
    out.head<5>() = m5_.solve<1>(v.head<5>());
    out.tail<3>() = v.tail<3>().cwiseQuotient(spin_);
    return out;
  }

  /// Mb^-1 Ab^T lambda.
  Vector8 constraintResponse(const Vector5& lambda) const {
    Eigen::Matrix<double, 5, 1> head = w_ * lambda;
    m5_.backwardInPlace(head);
    Vector8 out;
    out.head<5>() = head;
    out.tail<3>() = xs_ * lambda;
    return out;
  }

  /// S^-1 r.
  Vector5 schurSolve(const Vector5& r) const { return s_.solve<1>(r); }

  const Matrix58& ab() const { return ab_; }

 private:
  Matrix58 ab_;
  SmallCholesky<5> m5_, s_;
  Eigen::Vector3d spin_;
  Eigen::Matrix<double, 5, 5> w_;
  Eigen::Matrix<double, 3, 5> xs_;
};

// Mb u_dot = rhs + Ab^T lambda with Ab u_dot = -a_bias.
DynamicsSolution solveConstrained(const BodyState& b, const Vector8& rhs) {
  const ConstrainedSystem sys(b.mb, b.ab);
  const Vector8 y = sys.massSolve(rhs);
  DynamicsSolution out;
  out.lambda = sys.schurSolve(-b.a_bias - b.ab * y);
  out.qdd = fromBodyRates(y + sys.constraintResponse(out.lambda));
  return out;
}

void requireFinite(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string(what) + ": non-finite input");
}

}  // namespace

Matrix8 massMatrix(const RobotParams& p, const Configuration& c) {
  return toCoordinates(bodyMass(p, c).dense());
}

Matrix8 massMatrixDerivative(const RobotParams& p, const Configuration& c, int k) {
  // theta_c = theta_p - phi.
  const BodyMass b = bodyMass(p, c);
  switch (k) {
    case kPhi:
      return -toCoordinates(b.d_tc.dense());
    case kThetaP:
      return toCoordinates(b.d_tc.dense() + b.d_tp.dense());
    case kBeta:
      return toCoordinates(b.d_b.dense());
    default:
      return Matrix8::Zero();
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
  const Vector8 u = toBodyRates(qd);
  return 0.5 * u.dot(bodyMass(p, c).times(u));
}

Vector8 coriolisForces(const RobotParams& p, const Configuration& c, const Vector8& qd) {
  return forcesFromBody(bodyState(p, c, qd).bias);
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
  return forcesFromBody(qb);
}

DynamicsSolution forwardDynamics(const RobotParams& p, const Configuration& c, const Vector8& qd,
                                 const Vector3& u, const Vector8& q_ext) {
  requireFinite(c.q.allFinite() && qd.allFinite() && u.allFinite() && q_ext.allFinite(),
                "forwardDynamics");
  const BodyState b = bodyState(p, c, qd);
  Vector8 q = q_ext;
  q.head<3>() += u;  // T_u u
  return solveConstrained(b, forcesToBody(q) - b.bias);
}

namespace {

// In body rates eq. 30 with the multipliers kept is [T^-T T_u, Ab^T] [u; lambda] = r, with
// r = Mb u_ddot + bias - T^-T q_ext. The torques enter four of its rows (forcesToBody of the
// axes): the wheels' spins u_l and u_r, and the platform's torque w_p with its reaction on the
// chassis w_c (-1). The other four rows and the sum of w_c's and w_p's hold the multipliers
// alone: five equations in five unknowns; then each torque is its row's remainder.
template <int K>
Eigen::Matrix<double, 5, K> multiplierRows(const Eigen::Matrix<double, 8, K>& v) {
  Eigen::Matrix<double, 5, K> out;
  out << v.row(kUx), v.row(kUy), v.row(kWf), v.row(kUc), v.row(kWc) + v.row(kWp);
  return out;
}

}  // namespace

InverseSolution InverseDynamicsAt::torquesAndMultipliers(const Vector8& r) const {
  InverseSolution out;
  out.lambda = multipliers_.solve(multiplierRows(r));
  out.u << r[kUl] - ab_.col(kUl).dot(out.lambda), r[kUr] - ab_.col(kUr).dot(out.lambda),
      r[kWp] - ab_.col(kWp).dot(out.lambda);
  return out;
}

InverseDynamicsAt::InverseDynamicsAt(const RobotParams& p, const Configuration& c,
                                     const Vector8& qd, const Vector8& q_ext,
                                     bool accelerations) {
  requireFinite(c.q.allFinite() && qd.allFinite() && q_ext.allFinite(), "inverseDynamics");
  const Frame fr = Frame::of(c);
  const BodyMass m = bodyMass(p, c, fr);
  mb_ = m.dense();
  rhs0_ = coriolisBody(m, toBodyRates(qd), qd) - forcesToBody(q_ext);
  const Matrix58 a = constraintMatrix(p, fr);
  ab_ = constraintsOnBodyRates(a);
  a_axes_ = a.leftCols<3>();
  a_bias_ = constraintBias(p, fr, qd);
  if (accelerations) passive_.compute(a.rightCols<5>());
  multipliers_.compute(multiplierRows<5>(ab_.transpose()));
}

namespace {

// The q_ddot of the axes' accelerations with the passive part from the constraints,
// A_passive q_ddot_passive = -A_dot q_dot - A_axes q_ddot_axes.
Vector8 withPassive(const SmallLu<5>& passive,
                    const Matrix53& a_axes, const Vector5& a_bias, const Vector3& qdd_axes) {
  Vector8 qdd;
  qdd << qdd_axes, passive.solve(-a_bias - a_axes * qdd_axes);
  return qdd;
}

}  // namespace

Vector8 InverseDynamicsAt::acceleration(const Vector3& qdd_axes) const {
  requireFinite(qdd_axes.allFinite(), "constrainedAcceleration");
  return withPassive(passive_, a_axes_, a_bias_, qdd_axes);
}

InverseSolution InverseDynamicsAt::solve(const Vector8& qdd) const {
  requireFinite(qdd.allFinite(), "inverseDynamics");
  const Vector8 udd = toBodyRates(qdd);
  const Vector5 residual = ab_ * udd + a_bias_;
  const double scale = 1.0 + (ab_.cwiseAbs() * udd.cwiseAbs()).maxCoeff();
  if (!(residual.cwiseAbs().maxCoeff() <= 1e-8 * scale)) {
    throw std::invalid_argument("inverseDynamics: q_ddot violates the constraints");
  }
  return torquesAndMultipliers(inertial(qdd) + rhs0_);
}

Vector8 InverseDynamicsAt::inertial(const Vector8& qdd) const {
  return mb_.lazyProduct(toBodyRates(qdd));  // T is constant
}

InverseDynamicsAt::Affine InverseDynamicsAt::affine() const {
  // Column by column: Eigen's solves and products of several right-hand sides take its general
  // (blocked) paths, which cost more at these sizes than the fixed-size vector ones.
  Affine out;
  for (int j = 0; j < 4; ++j) {
    // q_ddot of a = 0, and of each axis' unit acceleration less that; solve's right-hand side
    // alike (its biases in column 0 alone).
    const bool zero = j == 0;
    const Vector3 axes = zero ? Vector3::Zero().eval() : Vector3::Unit(j - 1).eval();
    out.qdd.col(j) = withPassive(passive_, a_axes_, zero ? a_bias_ : Vector5::Zero().eval(), axes);
    const Vector8 rhs = inertial(out.qdd.col(j));
    const InverseSolution x = torquesAndMultipliers(zero ? (rhs + rhs0_).eval() : rhs);
    out.solution.col(j) << x.u, x.lambda;
  }
  return out;
}

InverseSolution inverseDynamics(const RobotParams& p, const Configuration& c, const Vector8& qd,
                                const Vector8& qdd, const Vector8& q_ext) {
  return InverseDynamicsAt(p, c, qd, q_ext, false).solve(qdd);
}

Vector8 constrainedAcceleration(const RobotParams& p, const Configuration& c, const Vector8& qd,
                                const Vector3& qdd_axes) {
  const Matrix58 a = constraintMatrix(p, c);
  const SmallLu<5> passive(a.rightCols<5>());
  return withPassive(passive, a.leftCols<3>(), constraintBias(p, c, qd), qdd_axes);
}

Vector3 axisAccelerations(const RobotParams& p, const Configuration& c, const Vector3& nu,
                          const Vector3& u, const Vector8& q_ext) {
  requireFinite(c.q.allFinite() && nu.allFinite() && u.allFinite() && q_ext.allFinite(),
                "axisAccelerations");
  // q_dot = N nu with N = [I; J_dir] spans the motions the constraints allow, and A N = 0, so
  // N^T removes the constraint forces: (N^T M N) nu_dot = N^T (Q - C q_dot - M N_dot nu). In
  // body rates (u = T q_dot) the same with Nb = T N and Mb.
  const Frame fr = Frame::of(c);
  const Matrix53 jd = directJacobian(p, fr);
  Vector8 qd;
  qd << nu, jd * nu;
  Eigen::Matrix<double, 8, 3> nb;
  for (int k = 0; k < 3; ++k) {
    Vector8 col;
    col << Vector3::Unit(k), jd.col(k);
    nb.col(k) = toBodyRates(col);
  }
  const BodyMass m = bodyMass(p, c, fr);
  const Vector8 u_b = toBodyRates(qd);
  Vector8 q = q_ext;
  q.head<3>() += u;  // T_u u
  const Vector8 rhs = forcesToBody(q) - coriolisBody(m, u_b, qd) -
                      m.times(toBodyRates(heldRateAccelerations(p, fr, nu)));
  Eigen::Matrix<double, 8, 3> mn;
  for (int k = 0; k < 3; ++k) mn.col(k) = m.times(nb.col(k));
  SmallCholesky<3> reduced;
  if (!reduced.compute(nb.transpose() * mn)) {
    throw std::invalid_argument("axisAccelerations: reduced mass matrix not positive definite");
  }
  return reduced.solve<1>(nb.transpose() * rhs);
}

std::array<double, 3> staticNormalLoads(const RobotParams& p, const Configuration& c) {
  return normalLoads(p, support(p, c));
}

std::array<double, 3> normalLoads(const RobotParams& p, const Support& s) {
  const std::array<double, 3> share = s.loadShares();
  const double weight = p.totalMass() * kGravity;
  return {weight * share[0], weight * share[1], weight * share[2]};
}

ContactForces contactForces(const RobotParams& p, const Configuration& c, const Vector5& lambda) {
  return contactForces(p, c, lambda, support(p, c));
}

ContactForces contactForces(const RobotParams& p, const Configuration& c, const Vector5& lambda,
                            const Support& sup) {
  return contactForces(p, contactDirections(c), lambda, normalLoads(p, sup));
}

ContactDirections contactDirections(const Configuration& c) {
  const double tc = c.thetaC(), b = c.beta();
  ContactDirections d;
  d.e1 = chassisAxis(tc);
  d.e2 = perp(d.e1);
  d.g = casterLateral(tc, b);
  d.f = -perp(d.g);
  return d;
}

ContactForces contactForces(const RobotParams& p, const ContactDirections& d, const Vector5& lambda,
                            const std::array<double, 3>& normal) {
  ContactForces out;
  out.normal = normal;
  const double nl = std::max(out.normal[0], 0.0), nr = std::max(out.normal[1], 0.0);
  const double share_l = nl + nr > 0.0 ? nl / (nl + nr) : 0.5;
  out.left = lambda[0] * d.e1 + share_l * lambda[2] * d.e2;
  out.right = lambda[1] * d.e1 + (1.0 - share_l) * lambda[2] * d.e2;
  out.caster = lambda[3] * d.g + lambda[4] * d.f;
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
