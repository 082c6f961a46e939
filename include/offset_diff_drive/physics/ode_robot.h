// The robot in ODE (docs/physics.md): six rigid bodies in 3D with the parameter set's masses
// and inertias, hinges for the wheel axles, the platform joint, the caster's swivel and its
// wheel, and a ground contact per wheel built by hand each step (no collision detection):
// a spring-damper normal as ERP/CFM, Coulomb friction along and across the rolling direction.
// ODE stays behind this header (the core is ODE-free; this library is the only code with ode/).
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>

#include "offset_diff_drive/axis_loops.h"
#include "offset_diff_drive/kinematics.h"
#include "offset_diff_drive/physics_settings.h"

namespace odd::physics {

using Vec3 = Eigen::Vector3d;

enum class Body : int { kChassis = 0, kLeftWheel, kRightWheel, kPlatform, kCasterFork, kCasterWheel };
constexpr int kBodyCount = 6;
const char* toString(Body b);
/// The body of a name of toString(); false for any other.
bool bodyFromString(const std::string& name, Body* b);

/// One wheel's contact with the floor over the last step.
struct Contact {
  bool lifted = true;          ///< no contact: the wheel is above the floor
  Vec3 point = Vec3::Zero();   ///< on the floor under the wheel's centre [m]
  double normal_force = 0;     ///< [N] (>= 0)
  double rolling_force = 0;    ///< along the wheel's rolling direction [N]
  double lateral_force = 0;    ///< across it [N]
  Vec3 force = Vec3::Zero();   ///< of the floor on the wheel, world frame [N]
  double rolling_slip = 0;     ///< speed of the wheel's contact point along the rolling direction [m/s]
  double lateral_slip = 0;     ///< and across it [m/s]
  double mu_rolling = 0, mu_lateral = 0;  ///< the floor's there [-]
  double depth = 0;            ///< penetration [m]
  /// |horizontal force| / the friction it may have, by the friction ellipse [-]: 0 lifted, or
  /// touching unloaded with no force; infinite unloaded with a force.
  double tractionUse() const;
};

/// The contacts: left wheel, right wheel, caster wheel (the core's order).
using Contacts = std::array<Contact, 3>;

class OdeRobot {
 public:
  /// The robot at rest in configuration c, settled on its contacts. Throws config::Error naming
  /// the value for parameters or settings ODE cannot take.
  OdeRobot(const RobotParams& p, const PhysicsSettings& s, const Configuration& c);
  ~OdeRobot();
  OdeRobot(const OdeRobot&) = delete;
  OdeRobot& operator=(const OdeRobot&) = delete;

  /// A force [N] on a body at a world point [m] during the next step only.
  void addForce(Body b, const Vec3& point, const Vec3& force);
  /// One step of h [s] (dWorldStep) with the motor torques u (left, right, platform) [N m] and
  /// the joints' viscous friction. A non-finite or exploding state is a fault: the step is
  /// refused from then on (healthy() false, fault() says why); it never yields NaN.
  void step(double h, const Vector3& u);
  /// One step of h [s] with the drives as velocity servos (AxisServos: their proportional term
  /// at the step's end, solved by ODE's joint motors within the step, so that a stiff loop on a
  /// light axis, a wheel off the floor or sliding, is stable at any step) and the joints'
  /// viscous friction. driveTorque() then tells the torques they gave.
  void step(double h, const AxisServos& servos);
  /// The drives' torques (left, right, platform) [N m] in the last step: the ones given, or the
  /// servos', read back from the joints' constraint torques about their axes.
  const Vector3& driveTorque() const { return drive_torque_; }
  /// Back to rest in configuration c (the same bodies and joints).
  void reset(const Configuration& c);
  /// A floor patch of other friction from now on, ahead of the earlier ones (config::Error when
  /// it is invalid, as PhysicsSettings::validate() says).
  void addPatch(const FrictionPatch& f);
  const PhysicsSettings& settings() const { return s_; }

  /// The planar configuration (docs/design.md#model-conventions): p from the platform joint,
  /// theta_c from the chassis, the joint angles unwrapped. Its rates alike.
  const Configuration& configuration() const { return q_; }
  const Vector8& rates() const { return qd_; }
  const Contacts& contacts() const { return contacts_; }
  double time() const { return t_; }
  double kineticEnergy() const;
  double potentialEnergy() const;  ///< m g z of the bodies [J]
  /// The largest distance between the two bodies' anchors of any joint [m] (constraint error).
  double jointError() const;
  Vec3 position(Body b) const;  ///< of the body's centre of mass [m]
  Vec3 velocity(Body b) const;  ///< [m/s]
  /// The world position of the platform axis at the platform's height and its heading.
  Vec3 platformPosition() const;
  bool healthy() const { return fault_.empty(); }
  const std::string& fault() const { return fault_; }
  /// Whether body b's material point at world point x moves [m/s].
  Vec3 pointVelocity(Body b, const Vec3& x) const;

 private:
  struct Ode;
  void build(const Configuration& c);
  // A step with the torques u (and the servos, where given).
  void advance(double h, const Vector3& u, const AxisServos* servos);
  void read(double h);
  void check();

  RobotParams p_;
  PhysicsSettings s_;
  std::unique_ptr<Ode> ode_;
  Configuration q_;
  Vector8 qd_ = Vector8::Zero();
  Contacts contacts_{};
  Vector3 drive_torque_ = Vector3::Zero();
  std::array<double, 5> last_angle_{};  // the hinges' wrapped angles at the last read
  double theta_c_ = 0;                  // unwrapped chassis heading [rad]
  double t_ = 0;
  long steps_ = 0;
  std::string fault_;
};

}  // namespace odd::physics
