#include "offset_diff_drive/kinematics.h"

#include "frame.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace odd {
namespace {

// Largest change of beta per RK4 sub-step [rad]; RK4's local error is then below 1e-9 rad.
constexpr double kCasterSubstep = 0.05;

// Chassis twist (v_W [m/s] along e1, theta_c_dot [rad/s]) as rows over (alpha_L_dot, alpha_R_dot).
Eigen::Matrix2d chassisFromWheels(const RobotParams& p) {
  Eigen::Matrix2d m;
  m << p.R / 2.0, p.R / 2.0,  //
      -p.R / p.d2, p.R / p.d2;
  return m;
}

// The passive caster rates are linear in the chassis twist (v_W, theta_c_dot):
//   beta_dot   = kv_b v_W + kw_b theta_c_dot   (lateral no-slip, K_dot . g = 0)
//   alpha_c_dot = kv_c v_W + kw_c theta_c_dot  (rolling, Rc alpha_c_dot = K_dot . f)
// from p_dot = v_W e1 + d1 theta_c_dot e2 and e1.g = cos(beta), e2.g = sin(beta),
// e1.f = sin(beta), e2.f = -cos(beta). Rows: (v_W coefficient, theta_c_dot coefficient).
Eigen::Matrix2d casterFromChassis(const RobotParams& p, double sb, double cb) {
  Eigen::Matrix2d m;
  m << -cb / p.d3, -((p.d1 + p.d4) * sb + p.d3) / p.d3,  //
      sb / p.Rc, -(p.d1 + p.d4) * cb / p.Rc;
  return m;
}

Eigen::Matrix2d casterFromChassis(const RobotParams& p, double beta) {
  return casterFromChassis(p, std::sin(beta), std::cos(beta));
}

// d/dbeta of casterFromChassis.
Eigen::Matrix2d casterFromChassisDerivative(const RobotParams& p, double sb, double cb) {
  Eigen::Matrix2d m;
  m << sb / p.d3, -(p.d1 + p.d4) * cb / p.d3,  //
      cb / p.Rc, (p.d1 + p.d4) * sb / p.Rc;
  return m;
}

// Chassis twist (v_W, theta_c_dot) as rows over the world velocity (x_dot, y_dot) of p:
// v_W = p_dot . e1, theta_c_dot = p_dot . e2 / d1 (no lateral slip of the axle).
Eigen::Matrix2d chassisFromVelocity(const RobotParams& p, double theta_c) {
  const Vec2 e1 = chassisAxis(theta_c), e2 = perp(e1);
  Eigen::Matrix2d m;
  m.row(0) = e1.transpose();
  m.row(1) = e2.transpose() / p.d1;
  return m;
}

}  // namespace

Configuration Configuration::fromPose(double x, double y, double theta_p, double theta_c,
                                      double beta) {
  Configuration c;
  c.q[kX] = x;
  c.q[kY] = y;
  c.q[kThetaP] = theta_p;
  c.q[kPhi] = theta_p - theta_c;
  c.q[kBeta] = beta;
  return c;
}

BodyPoints bodyPoints(const RobotParams& p, const Configuration& c) {
  const double tc = c.thetaC();
  const Vec2 e1 = chassisAxis(tc), e2 = perp(e1);
  BodyPoints b;
  b.p = c.p();
  b.axle = b.p - p.d1 * e1;
  b.wheel_l = b.axle + 0.5 * p.d2 * e2;
  b.wheel_r = b.axle - 0.5 * p.d2 * e2;
  b.caster_joint = b.p + p.d4 * e1;
  b.caster_contact = b.caster_joint + p.d3 * casterFork(tc, c.beta());
  return b;
}

namespace {

Matrix3 jacobianFrom(const RobotParams& p, const Vec2& e1) {
  // p_dot = v_W e1 + d1 theta_c_dot e2, theta_p_dot = theta_c_dot + phi_dot.
  const Vec2 e2 = perp(e1);
  const Eigen::Matrix2d cw = chassisFromWheels(p);
  Matrix3 j = Matrix3::Zero();
  j.block<2, 2>(0, 0) = e1 * cw.row(0) + p.d1 * e2 * cw.row(1);
  j.block<1, 2>(2, 0) = cw.row(1);
  j(2, 2) = 1.0;
  return j;
}

}  // namespace

Matrix3 jacobian(const RobotParams& p, double theta_c) {
  return jacobianFrom(p, chassisAxis(theta_c));
}

Matrix3 inverseJacobian(const RobotParams& p, double theta_c) {
  const Eigen::Matrix2d cv = chassisFromVelocity(p, theta_c);
  // Wheel rates from the chassis twist: alpha_dot = (v_W -/+ (d2/2) theta_c_dot) / R.
  Eigen::Matrix2d wc;
  wc << 1.0 / p.R, -p.d2 / (2.0 * p.R),  //
      1.0 / p.R, p.d2 / (2.0 * p.R);
  Matrix3 j = Matrix3::Zero();
  j.block<2, 2>(0, 0) = wc * cv;
  j.block<1, 2>(2, 0) = -cv.row(1);  // phi_dot = theta_p_dot - theta_c_dot
  j(2, 2) = 1.0;
  return j;
}

Matrix53 directJacobian(const RobotParams& p, const Frame& fr) {
  Matrix53 j = Matrix53::Zero();
  j.topRows<3>() = jacobianFrom(p, fr.e1);
  j.block<2, 2>(3, 0) = casterFromChassis(p, fr.sb, fr.cb) * chassisFromWheels(p);
  return j;
}

Matrix53 directJacobian(const RobotParams& p, double theta_c, double beta) {
  return directJacobian(p, Frame::at(theta_c, beta));
}

Matrix53 augmentedInverseJacobian(const RobotParams& p, double theta_c, double beta) {
  Matrix53 j = Matrix53::Zero();
  j.topRows<3>() = inverseJacobian(p, theta_c);
  j.block<2, 2>(3, 0) = casterFromChassis(p, beta) * chassisFromVelocity(p, theta_c);
  return j;
}

double chassisHeadingFromWheels(const RobotParams& p, double theta_c0, double alpha_l,
                                double alpha_r) {
  return theta_c0 + p.R * (alpha_r - alpha_l) / p.d2;  // eq. 10
}

namespace {

// A(q) = constraintConstants(p) + constraintVarying(p, e1, e2, g, f, sin(beta), cos(beta)), the
// second linear in its vector and trigonometric arguments, so that dA/dtheta_c and dA/dbeta are
// the same function of those arguments' derivatives. Written from the geometry alone (not from
// the Jacobians above) so that tests can check one against the other; theta_c_dot enters as
// theta_p_dot - phi_dot.
Matrix58 constraintConstants(const RobotParams& p) {
  Matrix58 a = Matrix58::Zero();
  auto setTurn = [&](int row, double k) {  // k theta_c_dot
    a(row, kThetaP) = k;
    a(row, kPhi) = -k;
  };
  a(0, kAlphaL) = -p.R;  // left wheel centre velocity along e1 is R alpha_L_dot
  setTurn(0, -0.5 * p.d2);
  a(1, kAlphaR) = -p.R;  // right wheel
  setTurn(1, 0.5 * p.d2);
  setTurn(2, -p.d1);  // axle midpoint: no lateral velocity
  setTurn(3, p.d3);   // caster lateral no-slip, K_dot . g = 0
  a(3, kBeta) = p.d3;
  a(4, kAlphaC) = -p.Rc;  // caster rolling, K_dot . f = Rc alpha_c_dot
  return a;
}

Matrix58 constraintVarying(const RobotParams& p, const Vec2& e1, const Vec2& e2, const Vec2& g,
                           const Vec2& f, double sb, double cb) {
  Matrix58 a = Matrix58::Zero();
  a.block<1, 2>(0, kX) = e1.transpose();
  a.block<1, 2>(1, kX) = e1.transpose();
  a.block<1, 2>(2, kX) = e2.transpose();
  a.block<1, 2>(3, kX) = g.transpose();
  a(3, kThetaP) = p.d4 * sb;
  a(3, kPhi) = -p.d4 * sb;
  a.block<1, 2>(4, kX) = f.transpose();
  a(4, kThetaP) = -p.d4 * cb;
  a(4, kPhi) = p.d4 * cb;
  return a;
}

}  // namespace

Matrix58 constraintMatrix(const RobotParams& p, const Frame& fr) {
  return constraintConstants(p) + constraintVarying(p, fr.e1, fr.e2, fr.g, fr.f, fr.sb, fr.cb);
}

Vector5 constraintBias(const RobotParams& p, const Frame& fr, const Vector8& qd) {
  // A_dot = wc dA/dtheta_c + wb dA/dbeta, with d/dtheta_c: e1 -> e2, e2 -> -e1, g -> -f, f -> g
  // and d/dbeta: g -> -f, f -> g, sb -> cb, cb -> -sb; constraintVarying is linear in all of
  // them, so A_dot is one call.
  const double wc = qd[kThetaP] - qd[kPhi], wb = qd[kBeta], wf = wc + wb;
  return constraintVarying(p, wc * fr.e2, -wc * fr.e1, -wf * fr.f, wf * fr.g, wb * fr.cb,
                           -wb * fr.sb) *
         qd;
}

Matrix58 constraintMatrix(const RobotParams& p, const Configuration& c) {
  return constraintMatrix(p, Frame::of(c));
}

Vector5 constraintBias(const RobotParams& p, const Configuration& c, const Vector8& qd) {
  return constraintBias(p, Frame::of(c), qd);
}

Vector8 ratesFromAxes(const RobotParams& p, const Configuration& c, const Vector3& axis_rates) {
  const Vector5 passive = directJacobian(p, c.thetaC(), c.beta()) * axis_rates;
  Vector8 qd;
  qd << axis_rates, passive;
  return qd;
}

Vector8 heldRateAccelerations(const RobotParams& p, const Frame& fr, const Vector3& axis_rates) {
  // d/dt (N(q) nu) with nu constant: the chassis twist (v, w) stays, the frame turns.
  const Eigen::Vector2d chassis = chassisFromWheels(p) * axis_rates.head<2>();
  const double v = chassis[0], w = chassis[1];
  const double beta_dot = (casterFromChassis(p, fr.sb, fr.cb) * chassis)[0];
  Vector8 a = Vector8::Zero();
  const Vec2 pdd = v * w * fr.e2 - p.d1 * w * w * fr.e1;  // of p_dot = v e1 + d1 w e2
  a[kX] = pdd.x();
  a[kY] = pdd.y();
  a.tail<2>() = beta_dot * (casterFromChassisDerivative(p, fr.sb, fr.cb) * chassis);
  return a;
}

Vector8 heldRateAccelerations(const RobotParams& p, const Configuration& c,
                              const Vector3& axis_rates) {
  return heldRateAccelerations(p, Frame::of(c), axis_rates);
}

Vector3 axesFromTwist(const RobotParams& p, double theta_c, const Vector3& twist) {
  return inverseJacobian(p, theta_c) * twist;
}

Vector3 speedLimits(const RobotParams& p) {
  return Vector3(p.wheel_speed_max, p.wheel_speed_max, p.platform_speed_max);
}

Vector3 onSpeedLimits(const RobotParams& p, const Vector3& axis_rates) {
  const Vector3 limits = speedLimits(p);
  return axis_rates.cwiseMax(-limits).cwiseMin(limits);
}

LimitedTwist limitTwist(const RobotParams& p, double theta_c, const Vector3& twist) {
  if (!twist.allFinite()) throw std::invalid_argument("limitTwist: non-finite twist");
  const Vector3 rates = axesFromTwist(p, theta_c, twist);
  const Vector3 limits = speedLimits(p);
  double scale = 1.0;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(rates[i]) > limits[i]) scale = std::min(scale, limits[i] / std::abs(rates[i]));
  }
  return {scale * twist, onSpeedLimits(p, scale * rates), scale};
}

Configuration stepAxes(const RobotParams& p, const Configuration& c, const Vector3& axis_rates,
                       double dt) {
  const Eigen::Vector2d chassis = chassisFromWheels(p) * axis_rates.head<2>();
  const double v = chassis[0], w = chassis[1];
  const double tc0 = c.thetaC();

  Configuration out = c;
  // The axle midpoint W moves on an arc of curvature w/v: exact chord of the SE(2) exponential.
  const Vec2 w0 = c.p() - p.d1 * chassisAxis(tc0);
  const double half = 0.5 * w * dt;
  const Vec2 w1 = w0 + v * dt * sinc(half) * unit(tc0 + half);
  const Vec2 p1 = w1 + p.d1 * chassisAxis(tc0 + w * dt);
  out.q[kAlphaL] += axis_rates[0] * dt;
  out.q[kAlphaR] += axis_rates[1] * dt;
  out.q[kPhi] += axis_rates[2] * dt;
  out.q[kX] = p1.x();
  out.q[kY] = p1.y();
  out.q[kThetaP] += (w + axis_rates[2]) * dt;

  // Passive caster: (beta, alpha_c)' = casterFromChassis(beta) (v, w), autonomous in beta.
  const double rate_bound = (std::abs(v) + (p.d1 + p.d4 + p.d3) * std::abs(w)) / p.d3;
  const int n = std::max(1, static_cast<int>(std::ceil(rate_bound * dt / kCasterSubstep)));
  const double h = dt / n;
  const Eigen::Vector2d twist(v, w);
  auto f = [&](double beta) -> Eigen::Vector2d { return casterFromChassis(p, beta) * twist; };
  double beta = c.beta(), alpha_c = c.q[kAlphaC];
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d k1 = f(beta);
    const Eigen::Vector2d k2 = f(beta + 0.5 * h * k1[0]);
    const Eigen::Vector2d k3 = f(beta + 0.5 * h * k2[0]);
    const Eigen::Vector2d k4 = f(beta + h * k3[0]);
    beta += h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]);
    alpha_c += h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]);
  }
  out.q[kBeta] = beta;
  out.q[kAlphaC] = alpha_c;
  return out;
}

}  // namespace odd
