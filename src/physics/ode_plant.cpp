#include "offset_diff_drive/physics/ode_plant.h"

#include "offset_diff_drive/physics/ode_robot.h"

namespace odd::physics {
namespace {

class OdePlant : public Plant {
 public:
  OdePlant(const Scenario& sc, const RobotParams& p, const Configuration& c)
      : sc_(sc), p_(p), robot_(p, sc.physics, c) {}

  void step(double t, double h, const Vector3& u) override {
    for (const Impact& im : sc_.impacts) {
      if (!im.activeAt(t)) continue;
      const Configuration& c = robot_.configuration();
      const Vec2 f = im.forceAt(c);
      // At the fork's centre of mass, or at the platform axis at the platform's height.
      const Body b = im.point == ForcePoint::kCasterFork ? Body::kCasterFork : Body::kPlatform;
      const Vec2 x = forcePointPosition(p_, c, im.point);
      const double z = robot_.position(b).z();
      robot_.addForce(b, Vec3(x.x(), x.y(), z), Vec3(f.x(), f.y(), 0.0));
    }
    robot_.step(h, u);
    if (!robot_.healthy()) throw SimulationError("the ode model faulted: " + robot_.fault());
  }
  const Configuration& configuration() const override { return robot_.configuration(); }
  const Vector8& rates() const override { return robot_.rates(); }
  PlantObservation lastStep() const override { return observation(); }
  PlantObservation unpowered(double) override { return observation(); }

 private:
  PlantObservation observation() const {
    PlantObservation o;
    const Contacts& k = robot_.contacts();
    ContactForces& f = o.contact;
    std::array<Vec2*, 3> horizontal = {&f.left, &f.right, &f.caster};
    f.friction_demand = 0;
    f.traction_use_max = 0;
    for (int i = 0; i < 3; ++i) {
      *horizontal[i] = Vec2(k[i].force.x(), k[i].force.y());
      f.normal[i] = k[i].normal_force;
      f.traction_use[i] = k[i].tractionUse();
      f.friction_demand += horizontal[i]->norm();
      f.traction_use_max = std::max(f.traction_use_max, f.traction_use[i]);
      o.slip[i] = std::hypot(k[i].rolling_slip, k[i].lateral_slip);
      o.lifted[i] = k[i].lifted;
    }
    o.kinetic_energy = robot_.kineticEnergy();
    return o;
  }

  const Scenario& sc_;
  const RobotParams& p_;
  OdeRobot robot_;
};

}  // namespace

PlantFactory odePlantFactory() {
  return [](const Scenario& sc, const RobotParams& p,
            const Configuration& c) -> std::unique_ptr<Plant> {
    return std::make_unique<OdePlant>(sc, p, c);
  };
}

}  // namespace odd::physics
