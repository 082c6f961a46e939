// Benchmarks of the core's hot paths (make bench). Timing lives here, never in unit tests.
#include <benchmark/benchmark.h>

#include "offset_diff_drive/compensation.h"
#include "offset_diff_drive/drive/drive_controller.h"
#include "offset_diff_drive/dynamics.h"
#include "offset_diff_drive/kinematics.h"
#include "offset_diff_drive/path_dynamics.h"
#include "offset_diff_drive/physics/ode_plant.h"
#include "offset_diff_drive/physics/ode_robot.h"
#include "offset_diff_drive/scenario.h"
#include "offset_diff_drive/simulation.h"
#include "offset_diff_drive/strategies.h"

namespace {

std::string source(const std::string& rel) {
  return std::string(ODD_SOURCE_DIR) + "/" + rel;
}

const odd::RobotParams& otbot1() {
  static const odd::RobotParams p = odd::loadParams(source("config/params/otbot1.yaml"));
  return p;
}

// One command: compensation (eq. 25) then inverse kinematics with the speed limits.
void BM_CompensationPlusIk(benchmark::State& state) {
  const odd::RobotParams& p = otbot1();
  odd::CompensationSettings s;
  s.enabled = true;
  double tc = 3.0;
  for (auto _ : state) {
    tc += 1e-7;  // defeat caching of the trigonometry
    const odd::Compensated c = odd::compensate(s, p.d1, tc, odd::Vec2(1.2, 0.01), 0.05);
    const odd::LimitedTwist l = odd::limitTwist(p, tc, odd::Vector3(c.v.x(), c.v.y(), 0.1));
    benchmark::DoNotOptimize(l);
  }
}
BENCHMARK(BM_CompensationPlusIk);

void BM_AugmentedInverseJacobian(benchmark::State& state) {
  const odd::RobotParams& p = otbot1();
  double tc = 0.3;
  for (auto _ : state) {
    tc += 1e-7;
    benchmark::DoNotOptimize(odd::augmentedInverseJacobian(p, tc, 0.7));
  }
}
BENCHMARK(BM_AugmentedInverseJacobian);

// One command period of the kinematic model: exact chassis arc and RK4 caster.
void BM_KinematicStep(benchmark::State& state) {
  const odd::RobotParams& p = otbot1();
  odd::Configuration c = odd::Configuration::fromPose(0, 0, 0, 3.0, 0.0);
  const odd::Vector3 u(12.0, 11.0, 0.5);
  for (auto _ : state) {
    c = odd::stepAxes(p, c, u, 1e-3);
    benchmark::DoNotOptimize(c);
  }
}
BENCHMARK(BM_KinematicStep);

// The whole 6.6 s reversal at 1 kHz through the runner, no file output.
void BM_ReversalScenarioKinematic(benchmark::State& state) {
  odd::Scenario sc = odd::loadScenario(source("config/scenarios/reversal_uncompensated.yaml"));
  sc.model = odd::Model::kKinematic;
  const odd::RobotParams& p = otbot1();
  for (auto _ : state) {
    const odd::SimulationResult r = odd::simulate(sc, p);
    benchmark::DoNotOptimize(r.summary);
  }
  state.counters["sim_s_per_s"] =
      benchmark::Counter(6.6, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ReversalScenarioKinematic)->Unit(benchmark::kMillisecond);

// One evaluation of the forward dynamics (M, C q_dot, A, A_dot q_dot and the KKT solve).
void BM_ForwardDynamics(benchmark::State& state) {
  const odd::RobotParams& p = otbot1();
  odd::Configuration c = odd::Configuration::fromPose(0, 0, 0, 3.0, 0.4);
  const odd::Vector8 qd = odd::ratesFromAxes(p, c, odd::Vector3(12.0, 11.0, 0.5));
  for (auto _ : state) {
    c.q[odd::kPhi] += 1e-9;
    benchmark::DoNotOptimize(
        odd::forwardDynamics(p, c, qd, odd::Vector3(3.0, -2.0, 0.1), odd::Vector8::Zero()));
  }
}
BENCHMARK(BM_ForwardDynamics);

// One evaluation of the inverse dynamics, torques and multipliers.
void BM_InverseDynamics(benchmark::State& state) {
  const odd::RobotParams& p = otbot1();
  const odd::Configuration c = odd::Configuration::fromPose(0, 0, 0, 3.0, 0.4);
  const odd::Vector8 qd = odd::ratesFromAxes(p, c, odd::Vector3(12.0, 11.0, 0.5));
  const odd::Vector8 qdd = odd::constrainedAcceleration(p, c, qd, odd::Vector3(4.0, -3.0, 1.0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(odd::inverseDynamics(p, c, qd, qdd, odd::Vector8::Zero()));
  }
}
BENCHMARK(BM_InverseDynamics);

// One 1 ms step of the forward model: RK4 (four evaluations) and the constraint check.
void BM_ForwardStepRk4(benchmark::State& state) {
  const odd::RobotParams& p = otbot1();
  odd::Configuration c = odd::Configuration::fromPose(0, 0, 0, 3.0, 0.4);
  odd::Vector8 qd = odd::ratesFromAxes(p, c, odd::Vector3(12.0, 11.0, 0.5));
  auto none = [](double, const odd::Configuration&, const odd::Vector8&) {
    return odd::Vector8::Zero().eval();
  };
  double t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(odd::stepDynamics(p, c, qd, odd::Vector3(0.5, -0.5, 0.0), t, 1e-3,
                                               odd::Integrator::kRk4, none));
    t += 1e-3;
  }
}
BENCHMARK(BM_ForwardStepRk4);

// The whole 6.6 s compensated reversal at 1 kHz with each dynamic model.
void BM_ReversalScenarioDynamic(benchmark::State& state) {
  odd::Scenario sc = odd::loadScenario(source("config/scenarios/reversal_compensated.yaml"));
  sc.model = state.range(0) == 0 ? odd::Model::kInverse : odd::Model::kForward;
  state.SetLabel(odd::toString(sc.model));
  for (auto _ : state) {
    const odd::SimulationResult r = odd::simulate(sc, otbot1());
    benchmark::DoNotOptimize(r.summary);
  }
  state.counters["sim_s_per_s"] =
      benchmark::Counter(6.6, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ReversalScenarioDynamic)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Strategy A on the arcs scenario: plan the G1 chain and time-parameterise it into the 4 ms
// setpoint stream.
void BM_PlanArcsStrategyA(benchmark::State& state) {
  const odd::Scenario sc = odd::loadScenario(source("config/scenarios/arcs_tangent.yaml"));
  odd::StrategyLimits l = sc.limits;
  l.dt = sc.dt;
  for (auto _ : state) {
    odd::TangentArcStrategy a(otbot1().d1, sc.path, l, sc.replan_period, sc.lookahead);
    a.plan(0.0, odd::Vec2(0.05, -0.1), 0.1, 0.0);  // a merge from off the path
    const std::vector<odd::Setpoint> stream = a.plannedStream();
    benchmark::DoNotOptimize(stream.data());
  }
}
BENCHMARK(BM_PlanArcsStrategyA)->Unit(benchmark::kMicrosecond);

// One step of the ODE model: contacts rebuilt, dWorldStep (the exact LCP), read back, checked.
// Arg 0 with torques given (the runner's --model ode), Arg 1 with the drives as servos
// following rates (physics_node's PLC stand-in: three motor rows more in the LCP).
void BM_OdeStep(benchmark::State& state) {
  const odd::RobotParams& p = otbot1();
  odd::physics::OdeRobot robot(p, odd::PhysicsSettings{},
                               odd::Configuration::fromPose(0, 0, 0, odd::kPi, odd::kPi / 2));
  odd::AxisLoops loops;
  const odd::Vector3 target(20.0, 20.0, 0.0);  // pulling away, then rolling on
  for (auto _ : state) {
    if (state.range(0)) {
      robot.step(0.001, loops.servos(p, target));
      loops.advance(p, target - robot.rates().head<3>(), 0.001);
    } else {
      robot.step(0.001, odd::Vector3(2.0, 2.0, 0.0));
    }
    benchmark::DoNotOptimize(robot.configuration());
  }
  state.SetLabel(state.range(0) ? "servos" : "torques");
}
BENCHMARK(BM_OdeStep)->Arg(0)->Arg(1);

// The 6.6 s compensated reversal through the runner with the ODE model at 1 ms steps.
void BM_ReversalScenarioOde(benchmark::State& state) {
  odd::Scenario sc = odd::loadScenario(source("config/scenarios/reversal_compensated.yaml"));
  sc.model = odd::Model::kOde;
  const odd::PlantFactory ode = odd::physics::odePlantFactory();
  for (auto _ : state) {
    const odd::SimulationResult r = odd::simulate(sc, otbot1(), ode);
    benchmark::DoNotOptimize(r.summary);
  }
  state.counters["sim_s_per_s"] =
      benchmark::Counter(6.6, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ReversalScenarioOde)->Unit(benchmark::kMillisecond);

// A state's predictions (DemandAt) made both ways, with one prediction (Arg 0, 1) and with the
// three of drive_node's period within its bounds (Arg 2, 3): kMany (even) takes the affine maps
// first, kOne (odd) solves the dynamics for each.
void BM_DemandAt(benchmark::State& state) {
  const odd::RobotParams& p = otbot1();
  const odd::Configuration c = odd::Configuration::fromPose(0, 0, 0.3, 2.9, -1.2);
  const odd::Vector3 nu(-8.0, -9.0, 0.5);
  const auto how = state.range(0) & 1 ? odd::DemandAt::Predictions::kOne
                                      : odd::DemandAt::Predictions::kMany;
  const int n = state.range(0) & 2 ? 3 : 1;
  for (auto _ : state) {
    const odd::DemandAt at(p, c, nu, how);
    for (int k = 0; k < n; ++k) benchmark::DoNotOptimize(at.predict(odd::Vector3(k, 2.0, 0.1)));
  }
  state.SetLabel(std::string(state.range(0) & 1 ? "kOne" : "kMany") +
                 (n == 1 ? ", one prediction" : ", three predictions"));
}
BENCHMARK(BM_DemandAt)->DenseRange(0, 3);

// The dynamic limiter alone: a step within the bounds (the identity: the state's predictions
// and the check) and one it scales back (the closed forms, and the Illinois method for
// traction); bit 1 of the Arg looks 40 ms ahead (drive_node's while its kinematic limits act:
// one more inverse dynamics, kOne), bit 2 adds the PLC's feedback (the loops' response to the
// step: two more predictions and their share).
void BM_DynamicLimiter(benchmark::State& state) {
  const odd::RobotParams& p = otbot1();
  const odd::Configuration c = odd::Configuration::fromPose(0, 0, 0.3, 2.9, -1.2);
  const odd::Vector3 previous(-8.0, -9.0, 0.5);
  const bool limiting = state.range(0) & 1, ahead = state.range(0) & 2, loops = state.range(0) & 4;
  const double accel = limiting ? 400.0 : 5.0;  // [rad/s^2]
  const odd::Vector3 limited = previous + accel * 0.004 * previous.normalized();
  odd::DynamicBounds b;
  b.enabled = true;
  odd::drive::DriveFeedback fb;  // the loops catching up at 2 rad/s^2
  fb.torque = odd::predictDemand(p, c, previous, odd::Vector3(2.0, 2.0, 0.0)).torque;
  for (auto _ : state) {
    benchmark::DoNotOptimize(odd::drive::limitDynamics(p, c, previous, limited,
                                                       odd::Vector3(20, 20, 10), 0.004, b,
                                                       ahead ? 0.04 : 0.0, loops ? &fb : nullptr));
  }
  state.SetLabel(std::string(limiting ? "limiting" : "within the bounds") +
                 (ahead ? ", looking ahead" : "") + (loops ? ", the loops' response" : ""));
}
BENCHMARK(BM_DynamicLimiter)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->Arg(4)->Arg(5)->Arg(6)->Arg(7);

// drive_node's work per 4 ms period: one feedback sample into the odometry (exact arc and
// the caster's RK4), then a step: the mux, compensation, the speed and acceleration limits, IK,
// the predicted demand, and with Arg 1 the dynamic limiter.
void BM_DrivePeriod(benchmark::State& state) {
  const odd::RobotParams p = odd::loadParams(source("config/params/moby.yaml"));
  odd::drive::DriveSettings settings = odd::drive::DriveSettings::defaults(p);
  settings.dynamics.enabled = state.range(0) != 0;
  state.SetLabel(settings.dynamics.enabled ? "dynamic limiter on" : "dynamic limiter off");
  odd::drive::DriveController drive(p, settings);
  drive.setEnabled(true);
  double t = 0;
  odd::Vector3 axes = odd::Vector3::Zero();
  drive.odometry().update(t, 1, axes, {});
  for (auto _ : state) {
    t += 0.004;
    axes += odd::Vector3(-2.0, -2.1, 0.01) * 0.004;  // pulling, turning slightly
    drive.odometry().update(t, 1, axes, {});
    drive.mux().setCmdVel(t, odd::Vector3(-0.2, 0.01, 0.0));
    benchmark::DoNotOptimize(drive.step(t));
  }
}
BENCHMARK(BM_DrivePeriod)->Arg(0)->Arg(1);

// A plan's speed profile along 5 m (a line, an arc of 1.2 m radius, a line; 250 samples),
// with the trapezoid's limits alone (Arg 0) and bounded by the dynamics of otbot1 with a
// payload (Arg 1): what strategy A's replanning costs planner_node.
void BM_PlanProfile(benchmark::State& state) {
  odd::PathDynamics d;
  d.robot = otbot1();
  d.robot.payload_mass = 60.0;
  d.robot.h_payload = 0.7;
  d.bounds.enabled = state.range(0) != 0;
  odd::Path path(odd::Vec2::Zero(), 0.0);
  path.append(0.0, 1.5);
  path.append(1.0 / 1.2, 2.0);
  path.append(0.0, 1.5);
  const odd::DrivenPath driven = [&](double s) {
    const odd::PathPose pose = path.at(s);
    return odd::DrivenPoint{pose.heading - odd::gammaForCurvature(d.robot.d1, pose.curvature),
                            pose.curvature};
  };
  for (auto _ : state) {
    benchmark::DoNotOptimize(odd::dynamicProfile(d, driven, path.length(), 0.0, 0.0, 1.5, 1.0));
  }
  state.SetLabel(d.bounds.enabled ? "bounded by the dynamics" : "v_max and a_max alone");
}
BENCHMARK(BM_PlanProfile)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
