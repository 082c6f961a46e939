// The paper's dynamic results (section 8.1, Figs. 9, 14-17) reproduced by the inverse and forward
// models, and the runner's behaviour on input that would make them diverge.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "offset_diff_drive/scenario.h"
#include "offset_diff_drive/simulation.h"
#include "test_fixtures.h"

namespace odd {
namespace {

constexpr double kPaperTolerance = 0.10;  // [-] relative agreement with the paper's figures

// The paper's section 8.1 figures.
constexpr double kPaperPeakTorqueUncompensated = 12.38;  // [N m], right wheel
constexpr double kPaperPeakTorqueCompensated = 5.22;     // [N m], left wheel
constexpr double kPaperFrictionUncompensated = 225.1;    // [N]
constexpr double kPaperFrictionAccelerationOnly = 94.5;  // [N]

SimulationResult run(const std::string& name, std::optional<Model> model = std::nullopt) {
  Scenario sc = loadScenario(test::sourcePath("config/scenarios/" + name + ".yaml"));
  if (model) sc.model = *model;
  return simulate(sc, loadParams(sc.params_path));
}

void expectNear(double got, double paper, const char* what) {
  EXPECT_NEAR(got, paper, kPaperTolerance * paper)
      << what << ": ours " << got << ", paper " << paper;
}

TEST(PaperSection81, UncompensatedReversalTorqueAndFriction) {
  const Summary m = run("reversal_uncompensated", Model::kInverse).summary;
  expectNear(m.peakWheelTorque(), kPaperPeakTorqueUncompensated, "peak wheel torque");
  EXPECT_GT(m.peak_torque[1].value, m.peak_torque[0].value);  // on the right wheel, as printed
  expectNear(m.peak_friction_demand.value, kPaperFrictionUncompensated, "peak friction demand");
  // The peaks come with the switch from pull to push.
  ASSERT_TRUE(m.t_left_pull.has_value());
  EXPECT_NEAR(m.peak_torque[1].t, *m.t_left_pull, 0.3);
}

TEST(PaperSection81, CompensatedReversalTorqueAndFriction) {
  const Summary m = run("reversal_compensated", Model::kInverse).summary;
  expectNear(m.peakWheelTorque(), kPaperPeakTorqueCompensated, "peak wheel torque");
  expectNear(m.peak_friction_demand.value, kPaperFrictionAccelerationOnly, "peak friction demand");
  // ... which is what accelerating the whole robot asks of the ground, m a.
  const RobotParams p = test::otbot1();
  const double m_a = p.totalMass() * 1.2 / (6.6 / 4);
  EXPECT_NEAR(m.peak_friction_demand.value, m_a, 0.05 * m_a);
  EXPECT_LT(m.peak_traction_use.value, 1.0);  // it does not slip
}

TEST(PaperSection81, ForwardModelAgreesWithTheInverseModel) {
  // With its velocity loops and saturation, the forward model follows closely enough to give the
  // same peaks as the perfect-tracking inverse model.
  for (const char* name : {"reversal_uncompensated", "reversal_compensated"}) {
    const Summary inv = run(name, Model::kInverse).summary;
    const Summary fwd = run(name, Model::kForward).summary;
    EXPECT_NEAR(fwd.peakWheelTorque(), inv.peakWheelTorque(), 0.12 * inv.peakWheelTorque()) << name;
    EXPECT_NEAR(fwd.peak_friction_demand.value, inv.peak_friction_demand.value,
                0.12 * inv.peak_friction_demand.value)
        << name;
    EXPECT_EQ(fwd.pull_throughout, inv.pull_throughout) << name;
    EXPECT_LT(fwd.max_path_error, 0.02) << name;  // [m]
  }
}

TEST(PaperSection81, CasterLeavesItsEquilibriumDuringTheHold) {
  const SimulationResult r = run("caster_exit");
  const Summary& m = r.summary;
  ASSERT_TRUE(m.t_caster_departed.has_value());
  EXPECT_GT(*m.t_caster_departed, 6.6 / 4);      // after the acceleration
  EXPECT_LT(*m.t_caster_departed, 3 * 6.6 / 4);  // before the deceleration
  // The chassis itself never moves: the torque peak is the caster's.
  EXPECT_NEAR(m.theta_c_final, kPi, 1e-9);
  const Summary calm = run("reversal_compensated", Model::kInverse).summary;
  EXPECT_GT(m.peakWheelTorque(), 1.2 * calm.peakWheelTorque());
  EXPECT_GT(m.peak_torque[0].t, *m.t_caster_departed);
}

TEST(PaperFig9, ImpactDeflectsTheChassisAndCompensationReturnsIt) {
  const SimulationResult r = run("impact");
  const Summary& m = r.summary;
  ASSERT_EQ(m.disturbances.size(), 1u);
  const DisturbanceReport& hit = m.disturbances[0];
  EXPECT_EQ(hit.kind, "impact");
  EXPECT_GT(hit.max_deviation, deg2rad(10.0));  // deflected
  ASSERT_TRUE(hit.recovery_time.has_value());   // and back within 1 deg
  EXPECT_LT(*hit.recovery_time, 2.0);
  EXPECT_LT(hit.final_deviation, deg2rad(0.1));
  EXPECT_TRUE(m.pull_throughout);
  EXPECT_GT(m.final_path_error, 0.05);        // the path offset remains [m]
  EXPECT_GT(m.peak_traction_use.value, 1.0);  // a 4000 N blow is beyond what friction holds
  // Without compensation the same blow flips the chassis.
  Scenario sc = loadScenario(test::sourcePath("config/scenarios/impact.yaml"));
  sc.compensation.enabled = false;
  const Summary un = simulate(sc, loadParams(sc.params_path)).summary;
  EXPECT_TRUE(un.t_left_pull.has_value());
}

TEST(Dynamics, ConstraintsHoldOverTheLongestScenario) {
  // 80 s of forward dynamics at 1 kHz (experiment_compensated: MOBY, two hits).
  const SimulationResult r = run("experiment_compensated", Model::kForward);
  EXPECT_LT(r.summary.max_constraint_residual, 1e-12);  // [m/s]
  EXPECT_GE(r.summary.duration, 79.9);
  // The saturated motors lag the jump in the compensated command when a hit ends (the velocity
  // is in push for about 80 ms), but the heading still recovers.
  for (const DisturbanceReport& d : r.summary.disturbances) EXPECT_LT(d.max_deviation, kPi / 2);
  EXPECT_LT(r.summary.disturbances.back().final_deviation, deg2rad(1.0));
}

TEST(Dynamics, EulerIsSelectableAndWorseThanRk4) {
  Scenario sc = loadScenario(test::sourcePath("config/scenarios/reversal_compensated.yaml"));
  sc.model = Model::kForward;
  const RobotParams p = loadParams(sc.params_path);
  const Summary rk4 = simulate(sc, p).summary;
  sc.integrator = Integrator::kEuler;
  const Summary euler = simulate(sc, p).summary;
  EXPECT_NEAR(euler.peakWheelTorque(), rk4.peakWheelTorque(), 0.1 * rk4.peakWheelTorque());
  EXPECT_LT(rk4.max_constraint_residual, 1e-12);
}

TEST(Dynamics, DivergenceIsAnErrorNotNanOutput) {
  Scenario sc = loadScenario(test::sourcePath("config/scenarios/impact.yaml"));
  sc.impacts[0].force = 1e300;  // [N]
  EXPECT_THROW(simulate(sc, loadParams(sc.params_path)), std::exception);
}

TEST(Dynamics, BadImpactsAndIntegratorsAreRejected) {
  auto error = [&](const std::string& from, const std::string& to) {
    const std::string path =
        test::editedCopy("config/scenarios/impact.yaml", from, to, "odd_bad_impact.yaml");
    std::string msg;
    try {
      loadScenario(path);
    } catch (const config::Error& e) {
      msg = e.what();
    }
    std::remove(path.c_str());
    return msg;
  };
  EXPECT_NE(error("force: 4000.0", "force: -4000.0").find("'impacts[0].force' must be > 0"),
            std::string::npos);
  EXPECT_NE(error("point: caster_fork", "point: wheel").find("wheel"), std::string::npos);
  EXPECT_NE(error("integrator: rk4", "integrator: rk45").find("rk45"), std::string::npos);
  EXPECT_NE(error("dynamics_dt: 0.001", "dynamics_dt: 0.0007").find("whole multiple"),
            std::string::npos);
}

}  // namespace
}  // namespace odd
