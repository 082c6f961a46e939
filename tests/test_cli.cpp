// The oddrive tool as a user runs it: files, exact CSV header, exit codes and messages.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <yaml-cpp/yaml.h>

#include "offset_diff_drive/output.h"
#include "test_fixtures.h"

namespace odd {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code;
  std::string output;
};

CliRun oddrive(const std::string& args) {
  const std::string log = (fs::temp_directory_path() / "odd_cli.log").string();
  const int status =
      std::system((std::string(ODDRIVE_BIN) + " " + args + " > " + log + " 2>&1").c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

TEST(Cli, SimulateWritesTheDocumentedFiles) {
  const fs::path out = fs::temp_directory_path() / "odd_cli_run";
  fs::remove_all(out);
  const CliRun r =
      oddrive("simulate " + test::sourcePath("config/scenarios/reversal_compensated.yaml") +
              " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("reversal_compensated"), std::string::npos);

  std::ifstream csv(out / "trajectory.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t,x,y,theta_p,theta_c,phi,alpha_l,alpha_r,beta,alpha_c,"
                         "d_x,d_y,d_theta_p,d_theta_c,d_phi,d_alpha_l,d_alpha_r,d_beta,d_alpha_c,"
                         "cmd_vx,cmd_vy,cmd_wp,vx,vy,wp,gamma,gamma_goal,region,tipover_margin",
                         0),
            0u)
      << header;
  EXPECT_EQ(header, trajectoryCsvHeader(Model::kInverse));  // the scenario's model
  EXPECT_NE(header.find(",tau_l,tau_r,tau_phi,f_left,f_right,f_caster,friction_demand,"
                        "traction_use_max,kinetic_energy"),
            std::string::npos);
  int rows = 0;
  for (std::string line; std::getline(csv, line);) {
    ++rows;
    EXPECT_EQ(line.find("nan"), std::string::npos) << line;
  }
  EXPECT_EQ(rows, 6601);

  const nlohmann::json j = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  EXPECT_EQ(j["scenario"], "reversal_compensated");
  EXPECT_TRUE(j["pull_throughout"].get<bool>());
  EXPECT_TRUE(j["t_left_pull_s"].is_null());
  EXPECT_EQ(j["model"], "inverse");
  EXPECT_GT(j["peak_torque_left_nm"]["value"].get<double>(), 0.0);
  EXPECT_TRUE(j["peak_friction_demand_n"].contains("t_s"));
  EXPECT_TRUE(fs::exists(out / "reference.csv"));
  fs::remove_all(out);
}

TEST(Cli, BadInputGivesAClearErrorAndExitCode) {
  const CliRun missing = oddrive("simulate /nonexistent.yaml --out /tmp/x");
  EXPECT_EQ(missing.code, 2);  // a configuration error, as the README promises (CLI11 gave 105)
  EXPECT_NE(missing.output.find("nonexistent.yaml"), std::string::npos) << missing.output;

  const fs::path bad = fs::temp_directory_path() / "odd_cli_bad.yaml";
  std::ofstream(bad) << "name: x\nparams: otbot1\ndt: 0.004\ninitial: {theta_c_deg: 0}\n"
                        "command: {trapezoid: {direction_deg: 0, speed: 1, duration: 2}}\n"
                        "hitz: []\n";
  const CliRun r = oddrive("simulate " + bad.string() + " --out /tmp/odd_cli_bad");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unknown key 'hitz'"), std::string::npos) << r.output;
  fs::remove(bad);

  const CliRun model = oddrive("simulate " + test::sourcePath("config/scenarios/arcs.yaml") +
                               " --out /tmp/odd_cli_m --model sideways");
  EXPECT_EQ(model.code, 2);
  EXPECT_EQ(oddrive("--help").code, 0);
}

// Issue 19: `oddrive help` and `oddrive --version` said "A subcommand is required".
TEST(Cli, HelpVersionAndTheNodesParameters) {
  CliRun r = oddrive("help");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("Subcommands:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("simulate"), std::string::npos) << r.output;
  r = oddrive("--version");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output.rfind("oddrive 0.", 0), 0u) << r.output;
  r = oddrive("parameters drive_node");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("| `cmd_vel_timeout` | number | s | [0, 3600] | `0.5` |"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(oddrive("parameters no_such_node").code, 2);
}

// Issue 18: the closed loop's harness asks oddrive for what the core computes (its figures,
// the path's poses, the nodes' parameters) instead of computing them again.
TEST(Cli, SummarizePathAndNodesAnswerForAScenario) {
  const fs::path out = fs::temp_directory_path() / "odd_cli_summ";
  fs::remove_all(out);
  const std::string scenario = test::sourcePath("config/scenarios/experiment_compensated.yaml");
  ASSERT_EQ(oddrive("simulate " + scenario + " --out " + out.string() + " -q").code, 0);
  const CliRun s = oddrive("summarize " + (out / "trajectory.csv").string() + " --scenario " +
                           scenario + " --out " + (out / "again.json").string());
  ASSERT_EQ(s.code, 0) << s.output;
  const nlohmann::json a = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  const nlohmann::json b = nlohmann::json::parse(std::ifstream(out / "again.json"));
  EXPECT_EQ(a, b);
  EXPECT_EQ(a["disturbances"].size(), 2u);  // two hits
  EXPECT_TRUE(a["disturbances"][0].contains("t_max_heading_deviation_s"));
  std::ofstream(out / "bad.csv") << "t,x,y\n0,0,0\n";
  const CliRun bad = oddrive("summarize " + (out / "bad.csv").string() + " -s " + scenario);
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("required column 'theta_p' is missing"), std::string::npos)
      << bad.output;
  fs::remove_all(out);

  CliRun r = oddrive("path " + test::sourcePath("config/scenarios/arcs.yaml"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output.rfind("x,y,heading\n0,0,0\n4.330127019,2.5,1.047197551\n", 0), 0u)
      << r.output;
  r = oddrive("path " + test::sourcePath("config/scenarios/arcs.yaml") + " --step 0.5");
  EXPECT_EQ(r.output.rfind("x,y\n0,0\n", 0), 0u) << r.output;
  r = oddrive("path " + scenario);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("not a path"), std::string::npos) << r.output;

  r = oddrive("nodes " + test::sourcePath("config/scenarios/reversal_compensated.yaml"));
  ASSERT_EQ(r.code, 0) << r.output;
  const YAML::Node y = YAML::Load(r.output);
  EXPECT_NEAR(y["physics_node"]["initial_chassis_yaw"].as<double>(), deg2rad(179.0), 1e-12);
  EXPECT_TRUE(y["drive_node"]["compensation_enabled"].as<bool>());
  EXPECT_EQ(y["drive_node"]["compensation_bands"].size(), 1u);
  // Each number in its shortest spelling that reads back the same (yaml-cpp's own wrote 1e-06
  // as 9.9999999999999995e-07).
  EXPECT_NE(r.output.find("initial_chassis_yaw: 3.12413936106985\n"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("99999999"), std::string::npos) << r.output;
  // with a point before an exponent, which PyYAML (tests/e2e, rosparam) needs to see a float
  EXPECT_NE(r.output.find("compensation_min_speed: 1.0e-06\n"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("00000000"), std::string::npos) << r.output;
}

// Issue 17: the runner with drive_node's dynamic limiter, its bounds from a file of drive_node's
// parameters, refused as drive_node refuses them.
TEST(Cli, SimulateWithTheDynamicLimiter) {
  const fs::path out = fs::temp_directory_path() / "odd_cli_dyn";
  fs::remove_all(out);
  const fs::path drive = fs::temp_directory_path() / "odd_cli_drive.yaml";
  std::ofstream(drive) << "dynamic_torque_fraction: 0.1\n";
  const std::string scenario = test::sourcePath("config/scenarios/reversal_compensated.yaml");
  const CliRun r = oddrive("simulate " + scenario + " --out " + out.string() +
                           " --dynamic-limits --drive " + drive.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("dynamic limiter: changed the axis rates in "), std::string::npos)
      << r.output;
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  EXPECT_GT(j["rate_limited_steps"].get<int>(), 0);
  EXPECT_LE(j["peak_wheel_torque_nm"].get<double>(), 4.0 * 1.001);
  std::ofstream(drive) << "dynamic_torque_fraction: 1.5\n";
  const CliRun bad = oddrive("simulate " + scenario + " --out " + out.string() +
                             " --dynamic-limits --drive " + drive.string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("'dynamic_torque_fraction' = 1.5 is out of range"), std::string::npos)
      << bad.output;
  std::ofstream(drive) << "dynamic_torque_fraction: 0.5\ndynamic_torque_fraction: 0.9\n";
  const CliRun twice = oddrive("simulate " + scenario + " --out " + out.string() +
                               " --dynamic-limits --drive " + drive.string());
  EXPECT_EQ(twice.code, 2);
  EXPECT_NE(twice.output.find(":2: key 'dynamic_torque_fraction' is written twice"),
            std::string::npos)
      << twice.output;
  fs::remove_all(out);
  fs::remove(drive);
}

TEST(Cli, ParamsValidatesAFile) {
  const CliRun ok = oddrive("params " + test::sourcePath("config/params/moby.yaml"));
  EXPECT_EQ(ok.code, 0) << ok.output;
  EXPECT_NE(ok.output.find("d1 0.145 m"), std::string::npos) << ok.output;
}

}  // namespace
}  // namespace odd
