// A run's files read back: a trajectory.csv gives the same summary as the run it came from, a
// trajectory in its columns from elsewhere (a closed loop's bag) is summarized by the same code,
// and a malformed file is refused naming the row and the column.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "offset_diff_drive/output.h"
#include "test_fixtures.h"

namespace odd {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("odd_test_output_" + name);
  fs::remove_all(p);
  return p;
}

// The summary of the rows read back is the run's own, figure for figure: the CSV keeps every
// double exactly, so the JSON texts are equal.
void expectRoundTrip(const std::string& scenario, Model model) {
  Scenario sc = loadScenario(test::sourcePath("config/scenarios/" + scenario + ".yaml"));
  sc.model = model;
  const RobotParams p = loadParams(sc.params_path);
  const SimulationResult r = simulate(sc, p);
  const fs::path dir = scratch(scenario);
  writeRun(dir.string(), sc, p, r);
  const std::vector<Sample> back = readTrajectory((dir / "trajectory.csv").string());
  ASSERT_EQ(back.size(), r.samples.size());
  EXPECT_EQ(summaryJson(sc, p, summarize(sc, p, back)), summaryJson(sc, p, r.summary));
  for (size_t i = 0; i < back.size(); i += 97) {
    EXPECT_EQ(back[i].q.q, r.samples[i].q.q) << "row " << i;
    EXPECT_EQ(back[i].qd, r.samples[i].qd) << "row " << i;
    EXPECT_EQ(back[i].tau, r.samples[i].tau) << "row " << i;
  }
  fs::remove_all(dir);
}

TEST(Output, ATrajectoryReadBackGivesTheRunsSummary) {
  expectRoundTrip("experiment_compensated", Model::kKinematic);  // two hits
  expectRoundTrip("reversal_uncompensated", Model::kInverse);    // torques, leaves pull
  expectRoundTrip("impact", Model::kInverse);                    // an impact
}

// The required columns alone: a heading that swings by 30 deg after a hit at 1 s, is largest at
// 1.5 s and back at 2.5 s. Worked by hand: deviation max 30 deg at 1.5 s, final 0, recovered
// (within 1 deg) 2.5 - 1.2 = 1.3 s after the hit's end.
TEST(Output, TheRequiredColumnsAloneGiveTheHeadingFigures) {
  const fs::path dir = scratch("hand");
  fs::create_directories(dir);
  const std::string csv = (dir / "t.csv").string();
  {
    std::ofstream f(csv);
    f.precision(17);
    f << "beta,t,x,y,theta_p,theta_c\n";  // any order
    for (int i = 0; i <= 40; ++i) {
      const double t = 0.1 * i;
      double dev = 0;
      if (t > 1.0 && t <= 1.5) dev = 30.0 * (t - 1.0) / 0.5;
      if (t > 1.5 && t < 2.5) dev = 30.0 * (2.5 - t);
      f << 0.0 << "," << t << "," << 0.1 * t << ",0,0," << kPi + deg2rad(dev) << "\n";
    }
  }
  const std::vector<Sample> s = readTrajectory(csv);
  ASSERT_EQ(s.size(), 41u);
  EXPECT_NEAR(s[15].q.thetaC(), kPi + deg2rad(30.0), 1e-12);  // phi derived from theta_c
  EXPECT_DOUBLE_EQ(s[15].q.p().x(), 0.15);

  Scenario sc = loadScenario(test::sourcePath("config/scenarios/experiment_compensated.yaml"));
  sc.hits.resize(1);
  sc.hits[0].start = 1.0;
  sc.hits[0].duration = 0.2;
  sc.impacts.clear();
  sc.dt = 0.1;
  const Summary m = summarize(sc, loadParams(sc.params_path), s);
  ASSERT_EQ(m.disturbances.size(), 1u);
  const DisturbanceReport& d = m.disturbances[0];
  EXPECT_NEAR(rad2deg(d.max_deviation), 30.0, 1e-9);
  EXPECT_NEAR(d.t_max_deviation, 1.5, 1e-12);
  EXPECT_NEAR(rad2deg(d.final_deviation), 0.0, 1e-9);
  ASSERT_TRUE(d.recovery_time.has_value());
  EXPECT_NEAR(*d.recovery_time, 2.5 - 1.2, 1e-9);
  EXPECT_NEAR(rad2deg(m.theta_c_final - m.theta_c_initial), 0.0, 1e-9);
  EXPECT_EQ(m.max_constraint_residual, 0.0);  // no rates given: zero, as documented
  fs::remove_all(dir);
}

void expectRefused(const std::string& text, const std::string& words) {
  const fs::path dir = scratch("bad");
  fs::create_directories(dir);
  const std::string csv = (dir / "bad.csv").string();
  std::ofstream(csv) << text;
  try {
    readTrajectory(csv);
    ADD_FAILURE() << "accepted: " << text;
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.csv"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(Output, AMalformedTrajectoryIsRefusedNamingWhere) {
  expectRefused("", "no header row");
  expectRefused("t,x,y,theta_p,beta\n0,0,0,0,0\n", "required column 'theta_c' is missing");
  expectRefused("t,x,y,theta_p,theta_c,beta,speed\n", "unknown column 'speed'");
  expectRefused("t,x,y,theta_p,theta_c,beta,x\n", "column 'x' appears twice");
  expectRefused("t,x,y,theta_p,theta_c,beta\n0,0,0,0,0,0\n0.1,0,0,0,0\n",
                "row 3 has 5 values for 6 columns");
  expectRefused("t,x,y,theta_p,theta_c,beta\n0,0,0,0,0,0\n0.1,0,0,zero,0,0\n",
                "row 3, column 'theta_p': 'zero' is not a number");
  expectRefused("t,x,y,theta_p,theta_c,beta\n0,0,0,0,0,0\n0.1,0,0,1.5x,0,0\n", "'1.5x'");
  EXPECT_THROW(readTrajectory("/nonexistent/trajectory.csv"), config::Error);
}

}  // namespace
}  // namespace odd
