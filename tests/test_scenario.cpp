// The built-in scenarios reproduce what the paper reports at the kinematic level, and bad
// scenario files fail with a message that names the problem.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "offset_diff_drive/scenario.h"
#include "offset_diff_drive/simulation.h"
#include "test_fixtures.h"

namespace odd {
namespace {

SimulationResult run(const std::string& name) {
  const Scenario sc = loadScenario(test::sourcePath("config/scenarios/" + name + ".yaml"));
  return simulate(sc, loadParams(sc.params_path));
}

void expectSane(const SimulationResult& r) {
  for (const Sample& s : r.samples) {
    ASSERT_TRUE(s.q.q.allFinite()) << "t = " << s.t;
    ASSERT_TRUE(s.qd.allFinite()) << "t = " << s.t;
    ASSERT_TRUE(std::isfinite(s.gamma) && std::isfinite(s.gamma_goal)) << "t = " << s.t;
  }
  EXPECT_LT(r.summary.max_constraint_residual, 1e-12);  // [m/s]
}

TEST(Scenarios, ReversalUncompensatedSwitchesToPush) {
  const SimulationResult r = run("reversal_uncompensated");
  expectSane(r);
  const Summary& m = r.summary;
  ASSERT_TRUE(m.t_left_pull.has_value());
  EXPECT_GT(*m.t_left_pull, 0.5);
  EXPECT_LT(*m.t_left_pull, 6.6);
  EXPECT_NEAR(wrapAngle(m.theta_c_final), 0.0, deg2rad(1.0));  // pure push along +x
  EXPECT_NEAR(r.samples.back().t, 6.6, 1e-9);
  EXPECT_EQ(m.steps, 6600);
}

TEST(Scenarios, ReversalCompensatedStaysInPull) {
  const SimulationResult r = run("reversal_compensated");
  expectSane(r);
  const Summary& m = r.summary;
  EXPECT_TRUE(m.pull_throughout);
  for (const Sample& s : r.samples) {
    if (s.moving) {
      ASSERT_LT(std::cos(s.gamma), 0.0) << "t = " << s.t;
    }
  }
  // Stated bound: |gamma_err| never exceeds the initial 1 deg perturbation.
  EXPECT_LE(m.max_abs_gamma_err, deg2rad(1.0) + 1e-9);
  EXPECT_NEAR(m.theta_c_final, kPi, deg2rad(0.01));
  EXPECT_LT(m.max_path_error, 0.02);  // the correction's offset from the intended path [m]
}

TEST(Scenarios, ExperimentUncompensatedFlipsAfterTheFirstHit) {
  const SimulationResult r = run("experiment_uncompensated");
  expectSane(r);
  const Summary& m = r.summary;
  ASSERT_EQ(m.disturbances.size(), 2u);
  ASSERT_TRUE(m.t_left_pull.has_value());
  EXPECT_GE(*m.t_left_pull, 50.0);  // in pull until the first hit
  EXPECT_LT(*m.t_left_pull, 50.4);
  EXPECT_GT(m.disturbances[0].final_deviation, deg2rad(170.0));  // the flip ends near 180 deg
  EXPECT_NEAR(m.disturbances[0].final_deviation, kPi, deg2rad(10.0));
}

TEST(Scenarios, ExperimentCompensatedRecoversItsHeadingAfterEachHit) {
  const SimulationResult r = run("experiment_compensated");
  expectSane(r);
  const Summary& m = r.summary;
  EXPECT_TRUE(m.pull_throughout);  // from the reverse (t = 40 s) to the end
  ASSERT_EQ(m.disturbances.size(), 2u);
  for (const DisturbanceReport& h : m.disturbances) {
    EXPECT_GT(h.max_deviation, deg2rad(30.0));  // the hit does swing the chassis
    EXPECT_LT(h.max_deviation, deg2rad(90.0));
  }
  // The heading returns: 1.95 deg off when the second hit comes 11.2 s later (the k = 2
  // recovery, tan(dev/2) ~ exp(-c t / d1)), back within 1 deg by the end of the run.
  EXPECT_LT(m.disturbances[0].final_deviation, deg2rad(2.5));
  ASSERT_TRUE(m.disturbances[1].recovery_time.has_value());
  EXPECT_LT(*m.disturbances[1].recovery_time, 15.0);
  EXPECT_LT(m.disturbances[1].final_deviation, deg2rad(1.0));
}

// Kinematically (the ODE model's runs are test_ode_robot's); payload_turn, the dynamic limiter's
// reference, turns its payload beyond the support's edge by design.
TEST(Scenarios, AllBuiltInScenariosRunCleanly) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(test::sourcePath("config/scenarios"))) {
    Scenario sc = loadScenario(e.path().string());
    if (sc.model == Model::kOde) sc.model = Model::kKinematic;
    const SimulationResult r = simulate(sc, sc.robot());
    SCOPED_TRACE(sc.name);
    expectSane(r);
    if (sc.name != "payload_turn") {
      EXPECT_GT(r.summary.min_tipover_margin, 0.0);
    }
    EXPECT_EQ(r.summary.min_limit_scale, 1.0);  // no scenario needs the speed limits
    ++n;
  }
  EXPECT_EQ(n, 10);
}

// command.dynamic_profile: the strategy's speed profile bounded by the dynamics (planner_node's
// dynamic_limits), slower where the arcs with the payload ask for it; a bool, for a path only.
TEST(Scenarios, ADynamicProfileBoundsTheStrategysSpeed) {
  const std::string base = "config/scenarios/arcs_loaded.yaml";
  const Scenario plain = loadScenario(test::sourcePath(base));
  ASSERT_FALSE(plain.dynamic_profile);
  const std::string on = test::editedCopy(base, "dynamic_profile: false", "dynamic_profile: true",
                                          "odd_dynamic_profile.yaml");
  const Scenario bounded = loadScenario(on);
  std::remove(on.c_str());
  ASSERT_TRUE(bounded.dynamic_profile);
  const SimulationResult a = simulate(plain, plain.robot()), b = simulate(bounded, bounded.robot());
  EXPECT_GT(b.summary.duration, a.summary.duration + 0.2);
  double fastest_a = 0.0, fastest_b = 0.0;  // on the first arc (s in [1.2, 2.3] m)
  for (const Sample& x : a.samples) {
    if (x.q.q[kY] > 0.05 && x.q.q[kY] < 0.6) fastest_a = std::max(fastest_a, x.v.norm());
  }
  for (const Sample& x : b.samples) {
    if (x.q.q[kY] > 0.05 && x.q.q[kY] < 0.6) fastest_b = std::max(fastest_b, x.v.norm());
  }
  EXPECT_NEAR(fastest_a, 1.5, 1e-6);
  EXPECT_LT(fastest_b, 1.4);
  auto refused = [](const std::string& file, const std::string& from, const std::string& to) {
    const std::string bad = test::editedCopy(file, from, to, "odd_dynamic_profile_bad.yaml");
    try {
      loadScenario(bad);
      ADD_FAILURE() << to;
    } catch (const config::Error& e) {
      EXPECT_NE(std::string(e.what()).find("dynamic_profile"), std::string::npos) << e.what();
    }
    std::remove(bad.c_str());
  };
  refused(base, "dynamic_profile: false", "dynamic_profile: 1.5");
  refused("config/scenarios/reversal_compensated.yaml", "compensation:",
          "  dynamic_profile: true\ncompensation:");  // a velocity profile has no strategy
}

TEST(Scenarios, APayloadReplacesTheParameterSetsAndIsChecked) {
  const std::string base = "config/scenarios/reversal_compensated.yaml";
  const std::string ok = test::editedCopy(base, "compensation:",
                                          "payload: {mass: 20.0, x: 0.1, y: 0.0, height: 0.5}\n"
                                          "compensation:", "odd_payload.yaml");
  const RobotParams p = loadScenario(ok).robot();
  EXPECT_EQ(p.payload_mass, 20.0);
  EXPECT_EQ(p.payload_x, 0.1);
  EXPECT_EQ(p.h_payload, 0.5);
  EXPECT_NEAR(p.totalMass(), test::otbot1().totalMass() + 20.0, 1e-12);
  EXPECT_EQ(p.platform_kp, test::otbot1().platform_kp) << "the loops are the set's unless retuned";
  // Retuned for the payload: the platform loop's gains times the inertia ratio (the poles of
  // I s^2 + kp s + ki kept), the wheels' untouched.
  const std::string retuned = test::editedCopy(
      base, "compensation:",
      "payload: {mass: 20.0, x: 0.1, y: 0.2, height: 0.5, retune_platform_loop: true}\n"
      "compensation:",
      "odd_payload_retuned.yaml");
  const RobotParams r = loadScenario(retuned).robot();
  const RobotParams bare = test::otbot1();
  const double ratio = (bare.I_p + 20.0 * (0.1 * 0.1 + 0.2 * 0.2)) / bare.I_p;
  EXPECT_NEAR(r.platformInertia(), bare.I_p * ratio, 1e-12);
  EXPECT_NEAR(r.platform_kp, bare.platform_kp * ratio, 1e-12);
  EXPECT_NEAR(r.platform_ki, bare.platform_ki * ratio, 1e-12);
  EXPECT_EQ(r.wheel_kp, bare.wheel_kp);
  EXPECT_EQ(r.wheel_ki, bare.wheel_ki);
  std::remove(retuned.c_str());
  const std::string not_bool = test::editedCopy(
      base, "compensation:",
      "payload: {mass: 20.0, x: 0.1, y: 0.0, height: 0.5, retune_platform_loop: 2.0}\n"
      "compensation:",
      "odd_payload_bad.yaml");
  try {
    loadScenario(not_bool);
    ADD_FAILURE();
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("retune_platform_loop"), std::string::npos) << e.what();
  }
  std::remove(not_bool.c_str());
  const std::string typo = test::editedCopy(base, "compensation:",
                                            "payload: {mass: 20.0, x: 0.1, y: 0.0, hight: 0.5}\n"
                                            "compensation:", "odd_payload.yaml");
  try {
    loadScenario(typo);
    ADD_FAILURE();
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("hight"), std::string::npos) << e.what();
  }
  const std::string negative = test::editedCopy(base, "compensation:",
                                                "payload: {mass: -1.0, x: 0.1, y: 0.0, height: 0.5}"
                                                "\ncompensation:", "odd_payload.yaml");
  try {
    loadScenario(negative).robot();
    ADD_FAILURE();
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("payload_mass"), std::string::npos) << e.what();
  }
  std::remove(ok.c_str());
}

// ---------------------------------------------------------------------------------------------
class BadScenario : public ::testing::Test {
 protected:
  // A copy of reversal_compensated.yaml with `from` replaced by `to`, loaded and run: the error.
  std::string error(const std::string& from, const std::string& to) {
    path_ = test::editedCopy("config/scenarios/reversal_compensated.yaml", from, to,
                             "odd_bad_scenario.yaml");
    try {
      Scenario sc = loadScenario(path_);
      sc.params_path = test::sourcePath("config/params/otbot1.yaml");
      simulate(sc, loadParams(sc.params_path));
    } catch (const config::Error& e) {
      return e.what();
    }
    return "";
  }
  void TearDown() override { std::remove(path_.c_str()); }
  std::string path_;
};

TEST_F(BadScenario, UnknownKeyIsNamed) {
  const std::string e = error("dt: 0.001", "dt: 0.001\ndtt: 0.002");
  EXPECT_NE(e.find("unknown key 'dtt'"), std::string::npos) << e;
}

TEST_F(BadScenario, MissingFieldIsNamed) {
  const std::string e = error("dt: 0.001\n", "");
  EXPECT_NE(e.find("missing required key 'dt'"), std::string::npos) << e;
}

TEST_F(BadScenario, NanInTheCommandIsRejected) {
  const std::string e = error("speed: 1.2", "speed: .nan");
  EXPECT_NE(e.find("'speed'"), std::string::npos) << e;
  EXPECT_NE(e.find("finite"), std::string::npos) << e;
}

TEST_F(BadScenario, NanInAProfileBreakpointIsRejected) {
  const std::string e =
      error("trapezoid: {direction_deg: 0.0, speed: 1.2, duration: 6.6, ramp_fraction: 0.25}",
            "profile:\n    - [0.0, 0.0, 0.0, 0.0]\n    - [1.0, .nan, 0.0, 0.0]");
  EXPECT_NE(e.find("command.profile[1][1]"), std::string::npos) << e;
}

TEST_F(BadScenario, UnknownModelAndStrategyAreNamed) {
  EXPECT_NE(error("model: inverse", "model: sideways").find("model 'sideways' is not one of"),
            std::string::npos);
  EXPECT_NE(error("initial:", "initial:\n  align: sideways\n").find("sideways"), std::string::npos);
}

TEST_F(BadScenario, BadCompensationIsRejected) {
  EXPECT_NE(error("gain: 2.0", "gain: -1.0").find("gain"), std::string::npos);
  EXPECT_NE(error("enabled: true", "enabled: maybe").find("'enabled'"), std::string::npos);
}

// Issue 19: a scenario copied elsewhere resolved "params: otbot1" next to the copy and failed.
// A set's name finds the package's own sets wherever the file is; an unknown name says where it
// looked.
TEST(Scenarios, ACopyElsewhereStillFindsItsParameterSet) {
  const std::string copy =
      test::editedCopy("config/scenarios/reversal_compensated.yaml", "dt: 0.001", "dt: 0.001",
                       "odd_copied_scenario.yaml");
  const Scenario sc = loadScenario(copy);
  EXPECT_EQ(std::filesystem::path(sc.params_path),
            std::filesystem::path(test::sourcePath("config/params/otbot1.yaml"))
                .lexically_normal());
  EXPECT_NO_THROW(loadParams(sc.params_path));
  const std::string bad = test::editedCopy("config/scenarios/reversal_compensated.yaml",
                                           "params: otbot1", "params: otbot9",
                                           "odd_copied_scenario_bad.yaml");
  try {
    loadScenario(bad);
    ADD_FAILURE() << "params: otbot9 accepted";
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("no parameter set of that name"), std::string::npos)
        << e.what();
  }
  std::remove(copy.c_str());
  std::remove(bad.c_str());
}

TEST_F(BadScenario, TheFileIsNamed) {
  const std::string e = error("dt: 0.001", "dt: -0.001");
  EXPECT_NE(e.find("odd_bad_scenario.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("'scenario.dt' must be > 0"), std::string::npos) << e;
}

}  // namespace
}  // namespace odd
