#include "offset_diff_drive/physics/ode_robot.h"

#include <ode/ode.h>

#include <Eigen/Geometry>
#include <cmath>
#include <mutex>
#include <sstream>

#include "offset_diff_drive/dynamics.h"

namespace odd::physics {
namespace {

// The hinges, in the order of last_angle_.
enum Hinge { kLeftAxle = 0, kRightAxle, kPlatformJoint, kSwivel, kCasterAxle, kHingeCount };

constexpr double kMaxJointError = 0.01;  // [m] a joint pulled this far apart: exploded

Vec3 v3(const dReal* v) {
  return Vec3(v[0], v[1], v[2]);
}

// The body's rotation (ODE's 3x4 row-major) as a matrix.
Eigen::Matrix3d rotation(dBodyID b) {
  const dReal* r = dBodyGetRotation(b);
  Eigen::Matrix3d m;
  m << r[0], r[1], r[2], r[4], r[5], r[6], r[8], r[9], r[10];
  return m;
}

void setRotation(dBodyID b, const Eigen::Matrix3d& m) {
  dMatrix3 r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r[4 * i + j] = m(i, j);
    r[4 * i + 3] = 0;
  }
  dBodySetRotation(b, r);
}

Eigen::Matrix3d yaw(double a) {
  return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix();
}

// A mass at the body's origin with the inertia tensor I about it, in the body frame.
dMass mass(double m, const Eigen::Matrix3d& inertia) {
  dMass dm;
  dMassSetParameters(&dm, m, 0, 0, 0, inertia(0, 0), inertia(1, 1), inertia(2, 2), inertia(0, 1),
                     inertia(0, 2), inertia(1, 2));
  return dm;
}

Eigen::Matrix3d diag(double x, double y, double z) {
  return Vec3(x, y, z).asDiagonal();
}

// The inertia of a point mass m at offset d about the origin.
Eigen::Matrix3d pointInertia(double m, const Vec3& d) {
  return m * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
}

void initOde() {
  static std::once_flag once;
  std::call_once(once, [] { dInitODE2(0); });
}

}  // namespace

const char* toString(Body b) {
  static const char* kNames[] = {"chassis",  "left_wheel",  "right_wheel",
                                 "platform", "caster_fork", "caster_wheel"};
  return kNames[static_cast<int>(b)];
}

bool bodyFromString(const std::string& name, Body* b) {
  for (int i = 0; i < kBodyCount; ++i) {
    if (name == toString(static_cast<Body>(i))) {
      *b = static_cast<Body>(i);
      return true;
    }
  }
  return false;
}

double Contact::tractionUse() const {
  if (lifted) return 0.0;
  const double r = mu_rolling > 0 ? rolling_force / mu_rolling : 0.0;
  const double l = mu_lateral > 0 ? lateral_force / mu_lateral : 0.0;
  const double demand = std::hypot(r, l);
  // Touching but unloaded (the spring at zero as the wheel leaves the floor): nothing asked of
  // it is nothing used; anything asked is beyond what it has.
  if (!(normal_force > 0.0)) return demand > 0.0 ? std::numeric_limits<double>::infinity() : 0.0;
  return demand / normal_force;
}

struct OdeRobot::Ode {
  dWorldID world = nullptr;
  dJointGroupID contacts = nullptr;
  std::array<dBodyID, kBodyCount> body{};
  std::array<dJointID, kHingeCount> hinge{};
  std::array<dJointFeedback, 3> feedback{};        // of the contacts
  std::array<dJointFeedback, 3> hinge_feedback{};  // of the driven joints
  std::array<dJointID, 3> contact{};
  ~Ode() {
    if (contacts) dJointGroupDestroy(contacts);
    if (world) dWorldDestroy(world);  // its bodies and joints with it
  }
};

OdeRobot::OdeRobot(const RobotParams& p, const PhysicsSettings& s, const Configuration& c)
    : p_(p), s_(s), ode_(std::make_unique<Ode>()) {
  p_.validate();
  s_.validate();
  initOde();
  build(c);
}

OdeRobot::~OdeRobot() = default;

void OdeRobot::build(const Configuration& c) {
  Ode& o = *ode_;
  if (o.world) {
    dJointGroupDestroy(o.contacts);
    dWorldDestroy(o.world);
  }
  o.world = dWorldCreate();
  o.contacts = dJointGroupCreate(0);
  dWorldSetGravity(o.world, 0, 0, -kGravity);
  for (dBodyID& b : o.body) b = dBodyCreate(o.world);

  const RobotParams& p = p_;
  const double tc = c.thetaC(), tp = c.q[kThetaP], beta = c.beta();
  const Vec2 e1 = chassisAxis(tc), e2 = chassisLeft(tc);
  const Vec2 xy = c.p();
  const Vec3 P(xy.x(), xy.y(), 0.0);  // the platform axis on the floor
  const Vec3 E1(e1.x(), e1.y(), 0), E2(e2.x(), e2.y(), 0), Z = Vec3::UnitZ();
  // Static loads press the contacts in as deep as their springs need: no start-up transient.
  const std::array<double, 3> load = staticNormalLoads(p, c);
  auto sink = [&](int i) { return std::max(load[i], 0.0) / s_.contact_stiffness; };

  auto place = [&](Body b, const Vec3& x, const Eigen::Matrix3d& rot, double m,
                   const Eigen::Matrix3d& inertia) {
    dBodyID id = o.body[static_cast<int>(b)];
    const dMass dm = mass(m, inertia);
    dBodySetMass(id, &dm);
    dBodySetPosition(id, x.x(), x.y(), x.z());
    setRotation(id, rot);
  };
  // Chassis: its centre of mass at p + x_g e1, a flat body (yaw inertia as given, the others
  // half of it).
  const double z_sink = sink(0) * 0.5 + sink(1) * 0.5;
  place(Body::kChassis, P + p.x_g * E1 + (p.h_chassis - z_sink) * Z, yaw(tc), p.m_b,
        diag(p.I_b / 2, p.I_b / 2, p.I_b));
  // Wheels: centres at W +- (d2/2) e2, the axle along the body's y.
  const Vec3 W = P - p.d1 * E1;
  const Eigen::Matrix3d wheel_inertia = diag(p.I_w_rad, p.I_w_ax, p.I_w_rad);
  place(Body::kLeftWheel, W + 0.5 * p.d2 * E2 + (p.R - sink(0)) * Z, yaw(tc), p.m_w,
        wheel_inertia);
  place(Body::kRightWheel, W - 0.5 * p.d2 * E2 + (p.R - sink(1)) * Z, yaw(tc), p.m_w,
        wheel_inertia);
  // Platform with the payload: one body at their common centre of mass.
  const Vec3 plat(0, 0, p.h_platform);
  const Vec3 load_at(p.payload_x, p.payload_y, p.h_payload);
  const double m_plat = p.m_p + p.payload_mass;
  const Vec3 com = (p.m_p * plat + p.payload_mass * load_at) / m_plat;  // platform frame
  const Eigen::Matrix3d i_plat = diag(p.I_p / 2, p.I_p / 2, p.I_p) +
                                 pointInertia(p.m_p, plat - com) +
                                 pointInertia(p.payload_mass, load_at - com);
  place(Body::kPlatform, P + yaw(tp) * com - z_sink * Z, yaw(tp), m_plat, i_plat);
  // Caster fork: swivel at C = p + d4 e1 (height h_caster_swivel); its frame turned by beta,
  // so that f (from C to K) is its -y and g its x; its centre of mass halfway to the wheel.
  const Eigen::Matrix3d fork_rot = yaw(tc + beta);
  const Vec3 F = fork_rot * -Vec3::UnitY();
  const Vec3 C = P + p.d4 * E1 + p.h_caster_swivel * Z;
  const Vec3 K = P + p.d4 * E1 + p.d3 * F + (p.Rc - sink(2)) * Z;
  place(Body::kCasterFork, 0.5 * (C + K), fork_rot, p.m_cf, diag(p.I_cf / 2, p.I_cf / 2, p.I_cf));
  place(Body::kCasterWheel, K, fork_rot, p.m_cw, diag(p.I_cw_ax, p.I_cw_rad, p.I_cw_rad));

  // Hinges: body 1 turns relative to body 2 about the axis, as the joint's angle counts.
  auto hinge = [&](Hinge h, Body b1, Body b2, const Vec3& anchor, const Vec3& axis) {
    dJointID j = dJointCreateHinge(o.world, nullptr);
    dJointAttach(j, o.body[static_cast<int>(b1)], o.body[static_cast<int>(b2)]);
    dJointSetHingeAnchor(j, anchor.x(), anchor.y(), anchor.z());
    dJointSetHingeAxis(j, axis.x(), axis.y(), axis.z());
    o.hinge[h] = j;
  };
  auto centre = [&](Body b) { return v3(dBodyGetPosition(o.body[static_cast<int>(b)])); };
  hinge(kLeftAxle, Body::kLeftWheel, Body::kChassis, centre(Body::kLeftWheel), E2);
  hinge(kRightAxle, Body::kRightWheel, Body::kChassis, centre(Body::kRightWheel), E2);
  hinge(kPlatformJoint, Body::kPlatform, Body::kChassis, P + (p.h_chassis - z_sink) * Z, Z);
  hinge(kSwivel, Body::kCasterFork, Body::kChassis, C - 0.5 * (sink(0) + sink(1)) * Z, Z);
  hinge(kCasterAxle, Body::kCasterWheel, Body::kCasterFork, K, fork_rot * Vec3::UnitX());
  for (int j = 0; j < 3; ++j) dJointSetFeedback(o.hinge[j], &o.hinge_feedback[j]);

  q_ = c;
  qd_.setZero();
  theta_c_ = tc;
  for (int h = 0; h < kHingeCount; ++h) last_angle_[h] = dJointGetHingeAngle(o.hinge[h]);
  contacts_ = Contacts{};
  drive_torque_.setZero();
  t_ = 0;
  fault_.clear();
}

void OdeRobot::reset(const Configuration& c) {
  build(c);
}

void OdeRobot::addPatch(const FrictionPatch& f) {
  PhysicsSettings s = s_;
  s.patches.insert(s.patches.begin(), f);
  s.validate();
  s_ = std::move(s);
}

void OdeRobot::addForce(Body b, const Vec3& x, const Vec3& f) {
  dBodyAddForceAtPos(ode_->body[static_cast<int>(b)], f.x(), f.y(), f.z(), x.x(), x.y(), x.z());
}

void OdeRobot::step(double h, const Vector3& u) {
  if (!u.allFinite()) {
    if (healthy()) fault_ = "step refused: the torques must be finite";
    return;
  }
  advance(h, u, nullptr);
}

void OdeRobot::step(double h, const AxisServos& s) {
  bool valid =
      s.rate.allFinite() && s.gain.allFinite() && s.bias.allFinite() && s.limit.allFinite();
  for (int i = 0; i < 3; ++i) {
    valid = valid && s.limit[i] >= 0 && (s.limit[i] == 0 || s.gain[i] > 0);
  }
  if (!valid) {
    if (healthy()) fault_ = "step refused: the servos must be finite, powered ones with a gain > 0";
    return;
  }
  advance(h, Vector3::Zero(), &s);
}

void OdeRobot::advance(double h, const Vector3& u, const AxisServos* servos) {
  if (!healthy()) return;
  if (!(h > 0.0)) {
    fault_ = "step refused: h must be > 0";
    return;
  }
  Ode& o = *ode_;
  // Motors and viscous friction on the joints.
  const std::array<double, kHingeCount> drive = {u[0], u[1], u[2], 0.0, 0.0};
  const std::array<double, kHingeCount> damping = {p_.friction_wheel, p_.friction_wheel,
                                                   p_.friction_platform, p_.friction_caster_fork,
                                                   p_.friction_caster_wheel};
  for (int j = 0; j < kHingeCount; ++j) {
    dJointAddHingeTorque(o.hinge[j],
                         drive[j] - damping[j] * dJointGetHingeAngleRate(o.hinge[j]));
  }
  // The servos as ODE's joint motors: the row (rate - w) / CFM = gain (rate - w) + bias with
  // w at the step's end, within +-FMax; FMax 0 turns a motor off.
  for (int j = 0; j < 3; ++j) {
    const bool on = servos && servos->limit[j] > 0;
    dJointSetHingeParam(o.hinge[j], dParamFMax, on ? servos->limit[j] : 0.0);
    if (!on) continue;
    dJointSetHingeParam(o.hinge[j], dParamVel, servos->rate[j] + servos->bias[j] / servos->gain[j]);
    dJointSetHingeParam(o.hinge[j], dParamCFM, 1.0 / servos->gain[j]);
  }
  // The ground: a contact per wheel under its centre, remade every step.
  const double erp = h * s_.contact_stiffness / (h * s_.contact_stiffness + s_.contact_damping);
  const double cfm = 1.0 / (h * s_.contact_stiffness + s_.contact_damping);
  const std::array<Body, 3> wheels = {Body::kLeftWheel, Body::kRightWheel, Body::kCasterWheel};
  const std::array<double, 3> radius = {p_.R, p_.R, p_.Rc};
  for (int i = 0; i < 3; ++i) {
    dBodyID w = o.body[static_cast<int>(wheels[i])];
    const Vec3 x = v3(dBodyGetPosition(w));
    const Eigen::Matrix3d r = rotation(w);
    // The axle as it will be at the step's end, where ODE asks the constraint to hold: with
    // the direction of the step's start, a wheel turning at w_z rad/s would be held across a
    // direction w_z h behind its own, and two wheels on a turning axle would fight each other
    // up to their friction (seen: 265 N at 4.8 rad/s).
    const Vec3 w_now = v3(dBodyGetAngularVel(w));
    const Vec3 axle0 = i < 2 ? r.col(1) : r.col(0);
    const Vec3 axle = (axle0 + h * w_now.cross(axle0)).normalized();
    Contact& k = contacts_[i];
    k = Contact{};
    k.depth = radius[i] - x.z();
    o.contact[i] = nullptr;
    if (k.depth < 0.0) continue;  // above the floor: no contact, lifted
    Vec3 roll = axle.cross(Vec3::UnitZ());
    if (roll.norm() < 1e-6) continue;  // lying flat: no rolling direction (and no contact here)
    roll.normalize();
    k.lifted = false;
    k.point = Vec3(x.x(), x.y(), 0.0);
    s_.frictionAt(p_, x.x(), x.y(), &k.mu_rolling, &k.mu_lateral);
    dContact ct{};
    ct.surface.mode = dContactMu2 | dContactFDir1 | dContactApprox1 | dContactSoftERP |
                      dContactSoftCFM | dContactSlip1 | dContactSlip2;
    ct.surface.slip1 = s_.tyre_slip;
    ct.surface.slip2 = s_.tyre_slip;
    ct.surface.mu = k.mu_rolling;
    ct.surface.mu2 = k.mu_lateral;
    ct.surface.soft_erp = erp;
    ct.surface.soft_cfm = cfm;
    ct.geom.pos[0] = k.point.x();
    ct.geom.pos[1] = k.point.y();
    ct.geom.pos[2] = 0.0;
    ct.geom.normal[0] = 0;
    ct.geom.normal[1] = 0;
    ct.geom.normal[2] = 1;
    ct.geom.depth = k.depth;
    ct.fdir1[0] = roll.x();
    ct.fdir1[1] = roll.y();
    ct.fdir1[2] = roll.z();
    o.contact[i] = dJointCreateContact(o.world, o.contacts, &ct);
    dJointAttach(o.contact[i], w, nullptr);
    dJointSetFeedback(o.contact[i], &o.feedback[i]);
  }
  dWorldStep(o.world, h);
  t_ += h;
  // What the contacts did, read back from the constraint forces.
  for (int i = 0; i < 3; ++i) {
    Contact& k = contacts_[i];
    if (k.lifted) continue;
    dBodyID w = o.body[static_cast<int>(wheels[i])];
    const Eigen::Matrix3d r = rotation(w);
    const Vec3 axle = i < 2 ? r.col(1) : r.col(0);
    Vec3 roll = axle.cross(Vec3::UnitZ());
    roll = roll.norm() > 1e-6 ? roll.normalized() : Vec3::UnitX();
    const Vec3 lat = Vec3::UnitZ().cross(roll);
    k.force = v3(o.feedback[i].f1);
    k.normal_force = std::max(k.force.z(), 0.0);
    k.rolling_force = k.force.dot(roll);
    k.lateral_force = k.force.dot(lat);
    const Vec3 v = pointVelocity(wheels[i], k.point);
    k.rolling_slip = v.dot(roll);
    k.lateral_slip = v.dot(lat);
  }
  dJointGroupEmpty(o.contacts);
  // The motors' torques: the joint's torque on its first body about the axis through the
  // anchor (the positional rows act at the anchor, the angular ones across the axis).
  drive_torque_ = u;
  for (int j = 0; j < 3; ++j) {
    if (!servos || !(servos->limit[j] > 0)) continue;  // off: no motor row
    dVector3 anchor, axis;
    dJointGetHingeAnchor(o.hinge[j], anchor);
    dJointGetHingeAxis(o.hinge[j], axis);
    const dJointFeedback& f = o.hinge_feedback[j];
    const Vec3 arm = v3(anchor) - v3(dBodyGetPosition(dJointGetBody(o.hinge[j], 0)));
    drive_torque_[j] = (v3(f.t1) - arm.cross(v3(f.f1))).dot(v3(axis));
  }
  read(h);
  check();
}

void OdeRobot::read(double /*h*/) {
  Ode& o = *ode_;
  std::array<double, kHingeCount> angle{}, rate{};
  for (int j = 0; j < kHingeCount; ++j) {
    const double a = dJointGetHingeAngle(o.hinge[j]);
    angle[j] = wrapAngle(a - last_angle_[j]);  // the change since the last step, unwrapped
    last_angle_[j] = a;
    rate[j] = dJointGetHingeAngleRate(o.hinge[j]);
  }
  dBodyID chassis = o.body[static_cast<int>(Body::kChassis)];
  const Eigen::Matrix3d rc = rotation(chassis);
  theta_c_ += wrapAngle(std::atan2(rc(1, 0), rc(0, 0)) - wrapAngle(theta_c_));
  dVector3 anchor;
  dJointGetHingeAnchor2(o.hinge[kPlatformJoint], anchor);  // on the chassis
  q_.q[kAlphaL] += angle[kLeftAxle];
  q_.q[kAlphaR] += angle[kRightAxle];
  q_.q[kPhi] += angle[kPlatformJoint];
  q_.q[kX] = anchor[0];
  q_.q[kY] = anchor[1];
  q_.q[kThetaP] = theta_c_ + q_.q[kPhi];
  q_.q[kBeta] += angle[kSwivel];
  q_.q[kAlphaC] += angle[kCasterAxle];
  const Vec3 v = pointVelocity(Body::kChassis, v3(anchor));
  const double wc = dBodyGetAngularVel(chassis)[2];
  qd_ << rate[kLeftAxle], rate[kRightAxle], rate[kPlatformJoint], v.x(), v.y(),
      wc + rate[kPlatformJoint], rate[kSwivel], rate[kCasterAxle];
}

void OdeRobot::check() {
  for (int b = 0; b < kBodyCount; ++b) {
    const Vec3 x = position(static_cast<Body>(b)), v = velocity(static_cast<Body>(b));
    const Vec3 w = v3(dBodyGetAngularVel(ode_->body[b]));
    std::ostringstream why;
    if (!x.allFinite() || !v.allFinite() || !w.allFinite()) {
      why << "non-finite state of the " << toString(static_cast<Body>(b));
    } else if (v.norm() > s_.max_speed) {
      why << "the " << toString(static_cast<Body>(b)) << " moves at " << v.norm()
          << " m/s (max_speed " << s_.max_speed << ")";
    }
    if (!why.str().empty()) {
      fault_ = why.str() + " at t = " + std::to_string(t_) + " s: stopped";
      return;
    }
  }
  // The joints' error every 10th step: reading the anchors costs as much as a tenth of a step.
  if (!q_.q.allFinite() || !qd_.allFinite()) {
    fault_ = "non-finite joint state at t = " + std::to_string(t_) + " s: stopped";
  } else if (++steps_ % 10 == 0 && jointError() > kMaxJointError) {
    fault_ = "a joint came apart (" + std::to_string(jointError()) + " m) at t = " +
             std::to_string(t_) + " s: stopped";
  }
}

Vec3 OdeRobot::position(Body b) const {
  return v3(dBodyGetPosition(ode_->body[static_cast<int>(b)]));
}

Vec3 OdeRobot::velocity(Body b) const {
  return v3(dBodyGetLinearVel(ode_->body[static_cast<int>(b)]));
}

Vec3 OdeRobot::pointVelocity(Body b, const Vec3& x) const {
  dVector3 v;
  dBodyGetPointVel(ode_->body[static_cast<int>(b)], x.x(), x.y(), x.z(), v);
  return v3(v);
}

Vec3 OdeRobot::platformPosition() const {
  dVector3 a;
  dJointGetHingeAnchor(ode_->hinge[kPlatformJoint], a);
  return v3(a);
}

double OdeRobot::kineticEnergy() const {
  double e = 0;
  for (dBodyID b : ode_->body) {
    dMass m;
    dBodyGetMass(b, &m);
    const Vec3 v = v3(dBodyGetLinearVel(b)), w = v3(dBodyGetAngularVel(b));
    Eigen::Matrix3d i;
    i << m.I[0], m.I[1], m.I[2], m.I[4], m.I[5], m.I[6], m.I[8], m.I[9], m.I[10];
    const Eigen::Matrix3d r = rotation(b);
    e += 0.5 * m.mass * v.squaredNorm() + 0.5 * w.dot(r * i * r.transpose() * w);
  }
  return e;
}

double OdeRobot::potentialEnergy() const {
  double e = 0;
  for (dBodyID b : ode_->body) {
    dMass m;
    dBodyGetMass(b, &m);
    e += m.mass * kGravity * dBodyGetPosition(b)[2];
  }
  return e;
}

double OdeRobot::jointError() const {
  double worst = 0;
  for (dJointID j : ode_->hinge) {
    dVector3 a, b;
    dJointGetHingeAnchor(j, a);
    dJointGetHingeAnchor2(j, b);
    worst = std::max(worst, (v3(a) - v3(b)).norm());
  }
  return worst;
}

}  // namespace odd::physics
