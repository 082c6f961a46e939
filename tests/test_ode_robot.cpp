// The ODE model against the Lagrangian one and against physics: agreement on the reversals and
// the caster's exit (torques, path, caster, contact forces), energy without torque or friction,
// no creep at rest, step-size convergence, slip only beyond the traction budget, lift-off only
// where the tip-over margin is negative, and bad input refused by name.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "offset_diff_drive/axis_loops.h"
#include "offset_diff_drive/physics/ode_plant.h"
#include "offset_diff_drive/physics/ode_robot.h"
#include "offset_diff_drive/simulation.h"
#include "offset_diff_drive/stability.h"
#include "test_fixtures.h"

namespace odd::physics {
namespace {

// Agreement with the forward model where nothing slips (the bounds).
constexpr double kTorqueP95 = 0.05;     // [-] p95 of the wheel torques' relative error
constexpr double kPathTolerance = 0.01;  // [m]
constexpr double kCasterTolerance = deg2rad(2.0);  // [rad]
constexpr double kForceP95 = 0.05;      // [-] p95 of the contact forces' error / peak demand

Scenario scenario(const std::string& name) {
  return loadScenario(test::sourcePath("config/scenarios/" + name + ".yaml"));
}

SimulationResult run(Scenario sc, Model model) {
  sc.model = model;
  return simulate(sc, loadParams(sc.params_path), odePlantFactory());
}

double p95(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[static_cast<size_t>(0.95 * (v.size() - 1))];
}

struct Agreement {
  double torque_p95 = 0, path = 0, caster = 0, force_p95 = 0;
};

// Row by row over the run (the final, unpowered row left out: the plants differ there by
// definition).
Agreement compare(const SimulationResult& fwd, const SimulationResult& ode) {
  Agreement a;
  const size_t n = std::min(fwd.samples.size(), ode.samples.size()) - 1;
  double peak_tau = 0, peak_demand = 0;
  for (size_t i = 0; i < n; ++i) {
    peak_tau = std::max({peak_tau, std::abs(fwd.samples[i].tau[0]), std::abs(fwd.samples[i].tau[1])});
    peak_demand = std::max(peak_demand, fwd.samples[i].friction_demand);
  }
  std::vector<double> tau_err, force_err;
  for (size_t i = 0; i < n; ++i) {
    const Sample &f = fwd.samples[i], &o = ode.samples[i];
    for (int w = 0; w < 2; ++w) {
      // Relative to the torque, or to a tenth of the peak where it is small (sign changes).
      tau_err.push_back(std::abs(o.tau[w] - f.tau[w]) /
                        std::max(std::abs(f.tau[w]), 0.1 * peak_tau));
    }
    for (int c = 0; c < 3; ++c) {
      force_err.push_back(std::abs(o.contact_force[c] - f.contact_force[c]) / peak_demand);
    }
    a.path = std::max(a.path, (o.q.p() - f.q.p()).norm());
    a.caster = std::max(a.caster, std::abs(wrapAngle(o.q.beta() - f.q.beta())));
  }
  a.torque_p95 = p95(tau_err);
  a.force_p95 = p95(force_err);
  return a;
}

void expectAgreement(const std::string& what, const Scenario& sc) {
  const Agreement a = compare(run(sc, Model::kForward), run(sc, Model::kOde));
  std::printf("%s: wheel torques p95 %.2f %%, path %.1f mm, caster %.2f deg, contact forces p95 "
              "%.2f %% of the peak demand\n",
              what.c_str(), 100 * a.torque_p95, 1e3 * a.path, rad2deg(a.caster),
              100 * a.force_p95);
  EXPECT_LT(a.torque_p95, kTorqueP95) << what;
  EXPECT_LT(a.path, kPathTolerance) << what;
  EXPECT_LT(a.caster, kCasterTolerance) << what;
  EXPECT_LT(a.force_p95, kForceP95) << what;
}

TEST(OdeAgainstLagrangian, TheUncompensatedReversal) {
  expectAgreement("reversal_uncompensated", scenario("reversal_uncompensated"));
}

TEST(OdeAgainstLagrangian, TheCompensatedReversal) {
  expectAgreement("reversal_compensated", scenario("reversal_compensated"));
}

// The scenario's caster sits 1e-12 deg off its unstable equilibrium, so when it leaves is set
// by each model's rounding (1.85 s forward, 1.82 s ODE), growing at v / d3 = 30 /s. A seed of
// 1e-4 deg, far above the rounding, makes the departure the same in both (1.10 s).
TEST(OdeAgainstLagrangian, TheCastersExitFromASeed) {
  Scenario sc = scenario("caster_exit");
  sc.beta0 = -kPi / 2 + deg2rad(1e-4);
  expectAgreement("caster_exit (seed 1e-4 deg)", sc);
}

// ------------------------------------------------------------------------------------------

Configuration rest() {
  return Configuration::fromPose(0, 0, 0, 0, -kPi / 2);
}

TEST(OdePhysics, WithoutTorqueOrFrictionEnergyIsKept) {
  RobotParams p = test::otbot1();
  PhysicsSettings s;
  s.mu_rolling = s.mu_lateral = 0.0;  // an ice floor: the robot slides and spins freely
  OdeRobot r(p, s, rest());
  for (int i = 0; i < 100; ++i) {  // set it sliding and spinning
    r.addForce(Body::kChassis, r.position(Body::kChassis) + Vec3(0.2, 0, 0), Vec3(300, 200, 0));
    r.step(0.001, Vector3::Zero());
  }
  const double e0 = r.kineticEnergy() + r.potentialEnergy();
  const double ke0 = r.kineticEnergy();
  double worst = 0;
  for (int i = 0; i < 10000; ++i) {  // 10 s
    r.step(0.001, Vector3::Zero());
    worst = std::max(worst, std::abs(r.kineticEnergy() + r.potentialEnergy() - e0));
  }
  ASSERT_TRUE(r.healthy()) << r.fault();
  std::printf("10 s without torque or friction: kinetic energy %.2f J, energy drift %.4f J "
              "(%.3f %% of it)\n", ke0, worst, 100 * worst / ke0);
  EXPECT_GT(ke0, 10.0);
  EXPECT_LT(worst, 0.01 * ke0);  // 1 % of the kinetic energy over 10 s
}

TEST(OdePhysics, StandingStillItDoesNotCreep) {
  const RobotParams p = test::otbot1();
  OdeRobot r(p, PhysicsSettings{}, rest());
  AxisLoops loops;  // holding zero, as the PLC does for a zero command
  const Vec3 start = r.platformPosition();
  for (int i = 0; i < 60000; ++i) {  // a minute
    r.step(0.001, loops.torque(p, -r.rates().head<3>(), 0.001));
  }
  ASSERT_TRUE(r.healthy()) << r.fault();
  const double drift = (r.platformPosition() - start).head<2>().norm();
  std::printf("a minute at rest: %.4f mm of drift\n", drift * 1e3);
  EXPECT_LT(drift, 1e-3);
}

TEST(OdePhysics, HalfTheStepGivesTheSameRun) {
  Scenario sc = scenario("reversal_compensated");
  const SimulationResult a = run(sc, Model::kOde);
  sc.dynamics_dt = 0.0005;
  const SimulationResult b = run(sc, Model::kOde);
  double path = 0, tau = 0;
  for (size_t i = 0; i + 1 < a.samples.size(); ++i) {
    const Sample& x = a.samples[i];
    const Sample& y = b.samples[2 * i];  // the same time at half the step
    ASSERT_NEAR(x.t, y.t, 1e-9);
    path = std::max(path, (x.q.p() - y.q.p()).norm());
    tau = std::max(tau, std::abs(x.tau[0] - y.tau[0]));
  }
  std::printf("1 ms against 0.5 ms steps: path %.2f mm, left torque %.3f N m\n", path * 1e3, tau);
  EXPECT_LT(path, 1e-3);  // [m]
  EXPECT_LT(tau, 0.5);    // [N m] of a 5.6 N m peak
}

TEST(OdePhysics, WithinTheTractionBudgetTheTyresBarelySlip) {
  const SimulationResult r = run(scenario("reversal_compensated"), Model::kOde);
  double slip = 0, use = 0;
  for (const Sample& s : r.samples) {
    slip = std::max({slip, s.slip[0], s.slip[1], s.slip[2]});
    use = std::max(use, s.traction_use_max);
  }
  std::printf("compensated reversal: traction use %.2f, largest slip %.2f mm/s\n", use,
              slip * 1e3);
  EXPECT_LT(use, 0.5);
  EXPECT_LT(slip, 0.005);  // [m/s]: the tyres' compliance, 1e-5 m/s per N
}

// Where the core's traction budget is exceeded (the impact: traction use 5.2) the wheels slip;
// a blow within it (400 N) leaves them rolling.
TEST(OdePhysics, TheWheelsSlipWhereTheBudgetIsExceededAndOnlyThere) {
  auto worst = [](const SimulationResult& r) {
    double slip = 0;
    for (const Sample& s : r.samples) slip = std::max({slip, s.slip[0], s.slip[1]});
    return slip;
  };
  Scenario sc = scenario("impact");
  const SimulationResult fwd = run(sc, Model::kForward);
  const SimulationResult hard = run(sc, Model::kOde);
  ASSERT_GT(fwd.summary.peak_traction_use.value, 1.0);
  sc.impacts.front().force = 400.0;
  const SimulationResult soft_fwd = run(sc, Model::kForward);
  const SimulationResult soft = run(sc, Model::kOde);
  std::printf("impact: budget %.1f, slip %.3f m/s; 400 N: budget %.2f, slip %.4f m/s\n",
              fwd.summary.peak_traction_use.value, worst(hard),
              soft_fwd.summary.peak_traction_use.value, worst(soft));
  EXPECT_GT(worst(hard), 0.05);
  ASSERT_LT(soft_fwd.summary.peak_traction_use.value, 1.0);
  EXPECT_LT(worst(soft), 0.01);
}

// A payload far out on the platform, which is turned: where the core's static tip-over margin
// goes negative a wheel lifts; with the margin clearly positive none does.
TEST(OdePhysics, AWheelLiftsWhereTheTipOverMarginIsNegative) {
  auto spin = [](double payload_y, double* min_margin) {
    RobotParams p = test::otbot1();
    p.payload_mass = 120.0;
    p.payload_y = payload_y;
    OdeRobot r(p, PhysicsSettings{}, rest());
    AxisLoops loops;
    bool lifted = false;
    *min_margin = 1e9;
    for (int i = 0; i < 4000 && r.healthy(); ++i) {  // the platform turned at 1 rad/s
      r.step(0.001, loops.torque(p, Vector3(0, 0, 1.0) - r.rates().head<3>(), 0.001));
      *min_margin = std::min(*min_margin, tipoverMargin(p, r.configuration()));
      for (const Contact& k : r.contacts()) lifted = lifted || k.lifted;
    }
    return lifted;
  };
  double margin_far = 0, margin_near = 0;
  const bool far = spin(0.45, &margin_far), near = spin(0.05, &margin_near);
  std::printf("payload 120 kg at 0.45 m: margin down to %.3f m, lifted %d; at 0.05 m: %.3f m, "
              "lifted %d\n", margin_far, far, margin_near, near);
  ASSERT_LT(margin_far, 0.0);
  EXPECT_TRUE(far);
  ASSERT_GT(margin_near, 0.03);
  EXPECT_FALSE(near);
}

// The dynamic limiter's reference scenario (issue 17): its payload turned towards the edge lifts
// a wheel of the ODE robot when nothing slows the turn.
TEST(OdePhysics, ThePayloadTurnLiftsAWheelWithoutALimiter) {
  const Scenario sc = scenario("payload_turn");
  const RobotParams p = sc.robot();
  EXPECT_EQ(p.payload_mass, 120.0);
  EXPECT_EQ(p.h_payload, 0.45);
  const SimulationResult r = simulate(sc, p, odePlantFactory());
  int lifted = 0;
  for (const Sample& s : r.samples) lifted += s.lifted[0] || s.lifted[1] || s.lifted[2];
  EXPECT_LT(r.summary.min_tipover_margin, -0.1);  // [m] static: the payload beyond the edge
  EXPECT_GT(lifted, static_cast<int>(r.samples.size()) / 2);
}

// The traction use of one contact by the friction ellipse, by hand: (F_r / mu_r, F_l / mu_l)
// over N; a wheel touching the floor without load (the spring at zero as it leaves) uses
// nothing when nothing is asked of it, and is beyond its budget when something is.
TEST(OdePhysics, TheTractionUseOfAContactByHand) {
  Contact k;
  EXPECT_EQ(k.tractionUse(), 0.0);  // lifted
  k.lifted = false;
  k.mu_rolling = 0.8;
  k.mu_lateral = 0.5;
  k.normal_force = 100.0;
  k.rolling_force = 48.0;   // 0.6 of its 80 N
  k.lateral_force = -40.0;  // 0.8 of its 50 N
  EXPECT_NEAR(k.tractionUse(), 1.0, 1e-12);
  k.normal_force = 0.0;
  EXPECT_EQ(k.tractionUse(), std::numeric_limits<double>::infinity());
  k.rolling_force = k.lateral_force = 0.0;
  EXPECT_EQ(k.tractionUse(), 0.0);
}

TEST(OdePhysics, BadInputIsRefusedByName) {
  RobotParams p = test::otbot1();
  p.m_b = 0.0;
  try {
    OdeRobot r(p, PhysicsSettings{}, rest());
    FAIL() << "accepted a massless chassis";
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("m_b"), std::string::npos) << e.what();
  }
  PhysicsSettings s;
  s.contact_stiffness = -1.0;
  try {
    OdeRobot r(test::otbot1(), s, rest());
    FAIL() << "accepted a negative stiffness";
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("contact_stiffness"), std::string::npos) << e.what();
  }
}

// The drives as servos (AxisServos, ODE's joint motors): each step's torque is the PI law with
// the rate at the step's end, saturated at the limit, and the integral advances as the explicit
// loop's does.
TEST(OdeServos, TheirTorqueIsTheLoopsLawAtTheStepsEnd) {
  const RobotParams p = test::otbot1();
  OdeRobot r(p, PhysicsSettings{}, rest());
  AxisLoops loops;
  const Vector3 target(3.0, -2.0, 1.5);
  int saturated = 0, within = 0;
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    const AxisServos s = loops.servos(p, target);
    r.step(0.001, s);
    ASSERT_TRUE(r.healthy()) << r.fault();
    const Vector3 w = r.rates().head<3>();
    for (int i = 0; i < 3; ++i) {
      const double raw = s.gain[i] * (s.rate[i] - w[i]) + s.bias[i];
      const double law = std::clamp(raw, -s.limit[i], s.limit[i]);
      worst = std::max(worst, std::abs(r.driveTorque()[i] - law) / s.limit[i]);
      ++(std::abs(raw) > s.limit[i] ? saturated : within);
    }
    loops.advance(p, target - w, 0.001);
  }
  std::printf(
      "servos: torque against the law at the step's end within %.2e of the limit "
      "(%d saturated, %d within)\n",
      worst, saturated, within);
  EXPECT_LT(worst, 1e-3);    // ODE's step: the axis turns within it
  EXPECT_GT(saturated, 10);  // the start from rest
  EXPECT_GT(within, 1000);
  EXPECT_LT((r.rates().head<3>() - target).cwiseAbs().maxCoeff(), 1e-3);  // reached, held
}

// On the floor a wheel carries the robot's inertia and the explicit loop is stable: ramped up
// within the tyres' grip, the two give the same motion. On a floor too slippery to grip (mu
// 0.02) a wheel's own inertia is all the loop meets: kp h / I_w_ax = 2.9 > 2, and the explicit
// loop's torque chatters between its limits, while the servo's settles.
TEST(OdeServos, TheyMoveTheRobotAsTheExplicitLoopAndSettleWhereItChatters) {
  const RobotParams p = test::otbot1();
  const Vector3 target(4.0, 2.0, 1.0);
  struct Run {
    std::vector<Vector3> rate;
    double chatter = 0;  // [N m] the mean change of the left wheel's torque per step, last 0.5 s
  };
  auto drive = [&](const PhysicsSettings& ps, bool servo, double ramp) {
    OdeRobot r(p, ps, rest());
    AxisLoops loops;
    Run out;
    double last = 0;
    for (int k = 0; k < 1500; ++k) {
      const Vector3 w = target * std::min(1.0, 0.001 * (k + 1) / ramp);
      if (servo) {
        r.step(0.001, loops.servos(p, w));
        loops.advance(p, w - r.rates().head<3>(), 0.001);
      } else {
        r.step(0.001, loops.torque(p, w - r.rates().head<3>(), 0.001));
      }
      EXPECT_TRUE(r.healthy()) << r.fault();
      out.rate.push_back(r.rates().head<3>());
      if (k >= 1000) out.chatter += std::abs(r.driveTorque()[0] - last) / 500.0;
      last = r.driveTorque()[0];
    }
    return out;
  };
  const Run explicit_floor = drive({}, false, 0.5), servo_floor = drive({}, true, 0.5);
  double diff = 0;
  for (size_t k = 0; k < explicit_floor.rate.size(); ++k) {
    diff = std::max(diff, (explicit_floor.rate[k] - servo_floor.rate[k]).cwiseAbs().maxCoeff());
  }
  PhysicsSettings slippery;
  slippery.mu_rolling = slippery.mu_lateral = 0.02;
  const Run explicit_ice = drive(slippery, false, 1e-3), servo_ice = drive(slippery, true, 1e-3);
  std::printf(
      "servo against explicit, ramped on the floor: rates within %.4f rad/s; torque "
      "chatter on the floor %.3f / %.3f N m per step, slippery %.2f / %.4f (explicit / "
      "servo)\n",
      diff, explicit_floor.chatter, servo_floor.chatter, explicit_ice.chatter, servo_ice.chatter);
  EXPECT_LT(diff, 0.02);  // [rad/s]: 0.5 % of the target
  EXPECT_GT(explicit_ice.chatter, 10.0);
  EXPECT_LT(servo_ice.chatter, 0.1);
}

TEST(OdeServos, APoweredServoWithoutGainIsRefused) {
  OdeRobot r(test::otbot1(), PhysicsSettings{}, rest());
  AxisServos s;
  r.step(0.001, s);  // all unpowered: fine
  ASSERT_TRUE(r.healthy()) << r.fault();
  EXPECT_EQ(r.driveTorque(), Vector3::Zero());
  s.limit = Vector3(40, 40, 20);  // powered, gain 0
  r.step(0.001, s);
  EXPECT_FALSE(r.healthy());
  EXPECT_NE(r.fault().find("gain"), std::string::npos) << r.fault();
}

TEST(OdePhysics, AnExplodingSimulationIsAFaultNotNaN) {
  OdeRobot r(test::otbot1(), PhysicsSettings{}, rest());
  for (int i = 0; i < 200 && r.healthy(); ++i) r.step(0.001, Vector3(1e7, -1e7, 1e7));
  EXPECT_FALSE(r.healthy());
  EXPECT_FALSE(r.fault().empty());
  EXPECT_TRUE(r.configuration().q.allFinite());
  const Configuration frozen = r.configuration();
  r.step(0.001, Vector3::Zero());  // refused: nothing moves any more
  EXPECT_EQ(r.configuration().q, frozen.q);
  std::printf("exploding: %s\n", r.fault().c_str());
  // Through the runner the fault is an error naming it.
  Scenario sc = scenario("reversal_compensated");
  sc.physics.max_speed = 0.5;  // the reversal's 1.2 m/s now counts as exploding
  EXPECT_THROW(run(sc, Model::kOde), SimulationError);
}

}  // namespace
}  // namespace odd::physics
