#include "offset_diff_drive/stability.h"

#include <algorithm>

namespace odd {
namespace {

// The acceleration of a vector of fixed length turning at rate w with angular acceleration a.
Vec2 turning(const Vec2& v, double w, double a) {
  return a * perp(v) - w * w * v;
}

Vec2 weightedMean(const MassPoints& m) {
  Vec2 sum = Vec2::Zero();
  double mass = 0.0;
  for (const MassPoint& b : m) {
    sum += b.mass * b.at;
    mass += b.mass;
  }
  return sum / mass;
}

}  // namespace

namespace {

MassPoints massPoints(const RobotParams& p, const Configuration& c, const BodyPoints& b) {
  MassPoints m;
  m[kChassisBody] = {b.p + (p.x_g / p.d1) * (b.p - b.axle), p.h_chassis, p.m_b};  // p + x_g e1
  m[kLeftWheelBody] = {b.wheel_l, p.R, p.m_w};
  m[kRightWheelBody] = {b.wheel_r, p.R, p.m_w};
  m[kPlatformBody] = {b.p, p.h_platform, p.m_p};
  m[kCasterForkBody] = {0.5 * (b.caster_joint + b.caster_contact),
                        0.5 * (p.h_caster_swivel + p.Rc), p.m_cf};
  m[kCasterWheelBody] = {b.caster_contact, p.Rc, p.m_cw};
  m[kPayloadBody] = {b.p + rotate(Vec2(p.payload_x, p.payload_y), c.q[kThetaP]), p.h_payload,
                     p.payload_mass};
  return m;
}

MassAccelerations massAccelerations(const MassPoints& m, const BodyPoints& b, const Vector8& qd,
                                    const Vector8& qdd) {
  // Every point is p plus vectors turning with the chassis (theta_c = theta_p - phi), with the
  // caster fork (theta_c + beta) or with the platform (theta_p).
  const double wc = qd[kThetaP] - qd[kPhi], ac = qdd[kThetaP] - qdd[kPhi];
  const double wf = wc + qd[kBeta], af = ac + qdd[kBeta];
  const double wp = qd[kThetaP], ap = qdd[kThetaP];
  const Vec2 a_p(qdd[kX], qdd[kY]);
  const Vec2 a_joint = a_p + turning(b.caster_joint - b.p, wc, ac);
  MassAccelerations a;
  for (int i : {kChassisBody, kLeftWheelBody, kRightWheelBody}) {
    a[i] = a_p + turning(m[i].at - b.p, wc, ac);
  }
  a[kPlatformBody] = a_p;
  a[kCasterForkBody] = a_joint + turning(m[kCasterForkBody].at - b.caster_joint, wf, af);
  a[kCasterWheelBody] = a_joint + turning(b.caster_contact - b.caster_joint, wf, af);
  a[kPayloadBody] = a_p + turning(m[kPayloadBody].at - b.p, wp, ap);
  return a;
}

// The support triangle and the centre of mass, the zero-moment point at it (at rest).
Support supportOf(const BodyPoints& b, const MassPoints& m) {
  const Vec2 com = weightedMean(m);
  return {{b.wheel_l, b.wheel_r, b.caster_contact}, com, com};
}

// How far the inertial forces move the zero-moment point from the centre of mass [m]:
// -sum_i m_i h_i a_i / (g sum_i m_i).
Vec2 zmpShift(const RobotParams& p, const MassPoints& m, const MassAccelerations& a) {
  Vec2 moment = Vec2::Zero();  // sum m_i h_i a_i
  for (int i = 0; i < kMassBodyCount; ++i) moment += m[i].mass * m[i].height * a[i];
  return -moment / (kGravity * p.totalMass());
}

}  // namespace

MassPoints massPoints(const RobotParams& p, const Configuration& c) {
  return massPoints(p, c, bodyPoints(p, c));
}

MassAccelerations massAccelerations(const RobotParams& p, const Configuration& c,
                                    const Vector8& qd, const Vector8& qdd) {
  const BodyPoints b = bodyPoints(p, c);
  return massAccelerations(massPoints(p, c, b), b, qd, qdd);
}

Support support(const RobotParams& p, const Configuration& c) {
  const BodyPoints b = bodyPoints(p, c);
  return supportOf(b, massPoints(p, c, b));
}

Support dynamicSupport(const RobotParams& p, const Configuration& c, const Vector8& qd,
                       const Vector8& qdd) {
  const BodyPoints b = bodyPoints(p, c);
  const MassPoints m = massPoints(p, c, b);
  Support s = supportOf(b, m);
  s.zmp += zmpShift(p, m, massAccelerations(m, b, qd, qdd));
  return s;
}

SupportMap dynamicSupportMap(const RobotParams& p, const Configuration& c, const Vector8& qd) {
  const BodyPoints b = bodyPoints(p, c);
  const MassPoints m = massPoints(p, c, b);
  SupportMap out;
  out.at_rest_accel = supportOf(b, m);
  out.at_rest_accel.zmp += zmpShift(p, m, massAccelerations(m, b, qd, Vector8::Zero()));
  // The mass accelerations' part linear in q_ddot does not depend on q_dot.
  for (int j = 0; j < 8; ++j) {
    out.zmp_slope.col(j) =
        zmpShift(p, m, massAccelerations(m, b, Vector8::Zero(), Vector8::Unit(j)));
  }
  return out;
}

std::array<double, 3> Support::edgeDistances() const {
  // Orientation of the triangle, so that "inside" is positive whatever the vertex order.
  const double orient =
      cross(triangle[1] - triangle[0], triangle[2] - triangle[0]) > 0.0 ? 1.0 : -1.0;
  std::array<double, 3> d;
  for (int i = 0; i < 3; ++i) {
    const Vec2 a = triangle[i], e = triangle[(i + 1) % 3] - a;
    d[i] = orient * cross(e, zmp - a) / e.norm();
  }
  return d;
}

double Support::tipoverMargin() const {
  const std::array<double, 3> d = edgeDistances();
  return std::min({d[0], d[1], d[2]});
}

std::array<double, 3> Support::loadShares() const {
  const std::array<Vec2, 3>& t = triangle;
  const double area = cross(t[1] - t[0], t[2] - t[0]);
  return {cross(t[1] - zmp, t[2] - zmp) / area, cross(t[2] - zmp, t[0] - zmp) / area,
          cross(t[0] - zmp, t[1] - zmp) / area};
}

Vec2 centreOfMass(const RobotParams& p, const Configuration& c) {
  return support(p, c).com;
}

double tipoverMargin(const RobotParams& p, const Configuration& c) {
  return support(p, c).tipoverMargin();
}

}  // namespace odd
