// oddrive: command-line front end of the core library.
//   oddrive simulate <scenario.yaml> --out DIR [--model kinematic] [--dynamic-limits]
//   oddrive params <params.yaml>
//   oddrive urdf <params.yaml>       the robot description, for robot_state_publisher
//   oddrive parameters <node>        a node's parameters: type, unit, range, default (Markdown)
//   oddrive summarize <trajectory.csv> --scenario <scenario.yaml>   summary.json of any run
//   oddrive path <scenario.yaml> [--step M]   the path's junction poses, or its polyline
//   oddrive nodes <scenario.yaml>    physics_node's, drive_node's (for a path planner_node's)
//                                    parameters for it (YAML), and with a payload the
//                                    parameter set they load
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>

#include "offset_diff_drive/drive/dynamic_limiter.h"
#include "offset_diff_drive/output.h"
#include "offset_diff_drive/params.h"
#include "offset_diff_drive/physics/ode_plant.h"
#include "offset_diff_drive/robot_description.h"
#include "offset_diff_drive/link/bridge_settings.h"
#include "offset_diff_drive/scenario.h"
#include "offset_diff_drive/settings/other_nodes.h"
#include "offset_diff_drive/simulation.h"
#include "offset_diff_drive/stability.h"

namespace {

// Each subcommand's arguments.
struct SimulateArgs {
  std::string scenario, out, model;
  bool quiet = false;
  bool dynamic_limits = false;
  std::string drive;  // drive_node's parameters for the limiter ("": its defaults)
};

// drive_node's dynamic limiter as the runner's rate filter, with drive_node's bounds and
// acceleration limits: its defaults, or those of a file of its parameters (config/drive.yaml).
odd::RateFilter dynamicLimiter(const SimulateArgs& a, const odd::Scenario& sc,
                               const odd::RobotParams& p) {
  odd::settings::DriveNode n;
  if (!a.drive.empty()) {
    odd::settings::driveNodeSchema().apply(
        odd::config::loadYamlFile(a.drive, "drive_node's parameter file"), &n, a.drive);
  }
  n.params_file = sc.params_path;
  const odd::drive::DriveSettings d = odd::settings::driveSettings(n, p);
  return odd::drive::runnerFilter(p, d.dynamics, d.accel_max);
}
struct FileArg {  // params, urdf, parameters (a node's name), nodes (a scenario)
  std::string file;
};
struct SummarizeArgs {
  std::string trajectory, scenario, out;
};
struct PathArgs {
  std::string scenario;
  double step = 0;
};

int simulate(const SimulateArgs& a) {
  odd::Scenario sc = odd::loadScenario(a.scenario);
  if (!a.model.empty()) sc.model = odd::parseModel(a.model);
  const odd::RobotParams p = sc.robot();
  const odd::RateFilter filter = a.dynamic_limits ? dynamicLimiter(a, sc, p) : odd::RateFilter{};
  const auto t0 = std::chrono::steady_clock::now();
  const odd::SimulationResult r = odd::simulate(sc, p, odd::physics::odePlantFactory(), filter);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  odd::writeRun(a.out, sc, p, r);
  if (a.quiet) return 0;
  const odd::Summary& m = r.summary;
  std::printf(
      "%s: %s model, %s, %d rows, commands every %.0f ms; %.2f s simulated in %.1f ms "
      "(%.0fx real time)\n",
      m.scenario.c_str(), odd::toString(m.model), m.params.c_str(), m.steps + 1, m.dt * 1e3,
      m.duration, wall * 1e3, m.duration / std::max(wall, 1e-9));
  if (!m.t_first_pull) {
    std::printf("  never in the pull region\n");
  } else if (m.t_left_pull) {
    std::printf("  in pull from t = %.3f s, left it at t = %.3f s\n", *m.t_first_pull,
                *m.t_left_pull);
  } else {
    std::printf("  in pull from t = %.3f s to the end\n", *m.t_first_pull);
  }
  std::printf(
      "  theta_c %.2f -> %.2f deg, max |gamma_err| in pull %.3f deg, max path error %.4f m\n",
      odd::rad2deg(m.theta_c_initial), odd::rad2deg(m.theta_c_final),
      odd::rad2deg(m.max_abs_gamma_err), m.max_path_error);
  if (m.t_caster_departed) {  // its swing away from where it started (Fig. 17)
    std::printf("  the caster left its initial angle (by more than 0.1 rad) at t = %.3f s\n",
                *m.t_caster_departed);
  }
  for (const odd::DisturbanceReport& h : m.disturbances) {
    const bool last = &h == &m.disturbances.back();
    std::printf("  %s at %.2f s for %.3f s: heading swung %.1f deg, %.2f deg off %s",
                h.kind.c_str(), h.start, h.duration, odd::rad2deg(h.max_deviation),
                odd::rad2deg(h.final_deviation), last ? "at the end" : "at the next disturbance");
    if (h.recovery_time) {
      std::printf(", within 1 deg %.1f s after it\n", *h.recovery_time);
    } else {
      std::printf(", not within 1 deg before %s\n", last ? "the end" : "the next disturbance");
    }
  }
  if (m.model != odd::Model::kKinematic) {
    std::printf(
        "  peak torque: left %.2f N m (t = %.3f s), right %.2f N m (t = %.3f s), platform %.2f N "
        "m\n",
        m.peak_torque[0].value, m.peak_torque[0].t, m.peak_torque[1].value, m.peak_torque[1].t,
        m.peak_torque[2].value);
    // A contact that loses its load (a wheel lifting) has no traction budget left: its use
    // is unbounded, and says so in words rather than as "inf".
    char use[64] = "unbounded (a contact lost its load)";
    if (std::isfinite(m.peak_traction_use.value)) {
      std::snprintf(use, sizeof use, "%.2f (friction over mu N)", m.peak_traction_use.value);
    }
    std::printf("  peak friction demand %.1f N (t = %.3f s), peak traction use %s\n",
                m.peak_friction_demand.value, m.peak_friction_demand.t, use);
  }
  if (filter) {
    std::printf("  dynamic limiter: changed the axis rates in %d of %d rows\n",
                m.rate_limited_steps, m.steps + 1);
  }
  std::printf("  wrote %s/{trajectory.csv,summary.json,reference.csv}\n", a.out.c_str());
  return 0;
}

int params(const FileArg& a) {
  const std::string& file = a.file;
  const odd::RobotParams p = odd::loadParams(file);
  const odd::Configuration c = odd::Configuration::fromPose(0, 0, 0, 0, -odd::kPi / 2);
  std::printf("%s: valid\n", file.c_str());
  std::printf("  R %.3f m, d1 %.3f m, d2 %.3f m, d3 %.3f m, d4 %.3f m, Rc %.3f m\n", p.R, p.d1,
              p.d2, p.d3, p.d4, p.Rc);
  std::printf("  total mass %.2f kg; static tip-over margin (caster trailing) %.3f m\n",
              p.totalMass(), odd::tipoverMargin(p, c));
  std::printf("  tightest pull turn radius d1 = %.3f m; wheel limit %.1f rad/s = %.2f m/s\n", p.d1,
              p.wheel_speed_max, p.wheel_speed_max * p.R);
  return 0;
}

// The table of a node's parameters; markers_node's own keys only (it reads drive_node's too).
int parameters(const FileArg& a) {
  using namespace odd::settings;
  const std::string& node = a.file;
  std::string table;
  if (node == "drive_node") table = driveNodeSchema().markdown();
  if (node == "planner_node") table = plannerNodeSchema().markdown();
  if (node == "physics_node") table = physicsNodeSchema().markdown();
  if (node == "plc_bridge") table = odd::link::bridgeSettingsSchema().markdown();
  if (node == "markers_node") table = markersOwnParameters();
  std::fputs(table.c_str(), stdout);
  return 0;
}

// A trajectory in the runner's columns (a closed loop's, from its bag) summarized as the runner
// summarizes its own: the same figures from the same code.
int summarize(const SummarizeArgs& a) {
  const std::string &csv = a.trajectory, &out = a.out;
  const odd::Scenario sc = odd::loadScenario(a.scenario);
  const odd::RobotParams p = sc.robot();
  const std::vector<odd::Sample> samples = odd::readTrajectory(csv);
  if (samples.empty()) throw odd::config::Error(csv + ": no rows");
  const std::string text = odd::summaryJson(sc, p, odd::summarize(sc, p, samples));
  if (out.empty()) {
    std::fputs(text.c_str(), stdout);
    return 0;
  }
  std::ofstream f(out);
  if (!(f << text)) throw std::runtime_error("cannot write '" + out + "'");
  return 0;
}

int path(const PathArgs& a) {
  const odd::Scenario sc = odd::loadScenario(a.scenario);
  if (sc.command != odd::CommandKind::kPath) {
    throw odd::config::Error(
        a.scenario + ": its command is a trapezoid or a profile (velocities in time), not a path");
  }
  if (a.step > 0) {
    std::printf("x,y\n");
    for (const odd::Vec2& v : sc.path.polyline(a.step)) std::printf("%.10g,%.10g\n", v.x(), v.y());
    return 0;
  }
  std::printf("x,y,heading\n");
  for (const odd::PathPose& j : sc.path.junctions()) {
    std::printf("%.10g,%.10g,%.10g\n", j.position.x(), j.position.y(), j.heading);
  }
  return 0;
}

// Each double of the tree in its shortest spelling that reads back the same (formatNumber, also
// for PyYAML, which tests/e2e and rosparam read this with): yaml-cpp writes a double with 17
// digits (1e-06 as 9.9999999999999995e-07). Only what it wrote for a double is spelt anew (a
// string "1.10" or "01" stays as it is).
void shortestNumbers(YAML::Node n) {
  if (n.IsScalar()) {
    const std::string& text = n.Scalar();
    char* end = nullptr;
    const double x = std::strtod(text.c_str(), &end);
    if (!text.empty() && *end == '\0' && std::isfinite(x) && YAML::Node(x).Scalar() == text) {
      n = odd::config::detail::formatNumber(x);
    }
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) shortestNumbers(n[i]);
  } else if (n.IsMap()) {
    for (auto kv : n) shortestNumbers(kv.second);
  }
}

int nodes(const FileArg& a) {
  const odd::Scenario sc = odd::loadScenario(a.file);
  YAML::Node parameters = odd::settings::scenarioNodeParameters(sc, sc.robot());
  shortestNumbers(parameters);
  YAML::Emitter e;
  e << parameters;
  std::printf("%s\n", e.c_str());
  return 0;
}

int urdf(const FileArg& a) {
  std::fputs(odd::robotDescription(odd::loadParams(a.file)).c_str(), stdout);
  return 0;
}

// Each subcommand's options and what it runs: the callback CLI11 calls for the subcommand given
// sets *run, which main() calls outside the parser.
using Runner = std::function<int()>;

template <typename Args>
void whenParsed(CLI::App* sub, std::shared_ptr<Args> a, Runner* run,
                int (*command)(const Args&)) {
  sub->callback([a, run, command] { *run = [a, command] { return command(*a); }; });
}

void addSubcommands(CLI::App& app, Runner* run) {
  auto sim = std::make_shared<SimulateArgs>();
  CLI::App* s = app.add_subcommand("simulate", "run a scenario and write its CSV and summary");
  s->add_option("scenario", sim->scenario, "scenario YAML (config/scenarios/*.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  s->add_option("--out,-o", sim->out, "output folder (created)")->required();
  s->add_option("--model,-m", sim->model,
                "kinematic, inverse, forward or ode (default: the scenario's)")
      ->check(CLI::IsMember({"kinematic", "inverse", "forward", "ode"}));
  s->add_flag("--quiet,-q", sim->quiet, "print nothing on success");
  s->add_flag("--dynamic-limits", sim->dynamic_limits,
              "drive_node's dynamic limiter between the command and the axes");
  s->add_option("--drive", sim->drive,
                "drive_node's parameters for the limiter (default: its defaults)")
      ->check(CLI::ExistingFile);
  whenParsed(s, sim, run, &simulate);

  auto file = [&](const char* name, const char* what, const char* arg, const char* doc,
                  int (*command)(const FileArg&)) {
    auto a = std::make_shared<FileArg>();
    CLI::App* c = app.add_subcommand(name, what);
    c->add_option(arg, a->file, doc)->required();
    whenParsed(c, a, run, command);
    return c;
  };
  file("params", "validate a parameter set and print key figures", "file",
       "parameter YAML (config/params/*.yaml)", &params);
  file("urdf", "print the robot description (URDF) of a parameter set", "file",
       "parameter YAML (config/params/*.yaml)", &urdf);
  file("parameters", "print a node's parameters with their type, unit, range and default", "node",
       "drive_node, planner_node, markers_node, physics_node or plc_bridge", &parameters)
      ->get_option("node")
      ->check(CLI::IsMember(
          {"drive_node", "planner_node", "markers_node", "physics_node", "plc_bridge"}));
  file("nodes",
       "print physics_node's, drive_node's (and for a path planner_node's) parameters that "
       "start a scenario (YAML; with a payload, the parameter set they load: parameter_set)",
       "scenario", "scenario YAML", &nodes)
      ->get_option("scenario")
      ->check(CLI::ExistingFile);

  auto sum = std::make_shared<SummarizeArgs>();
  CLI::App* m = app.add_subcommand(
      "summarize", "summarize a trajectory in trajectory.csv's columns as the runner does (JSON)");
  m->add_option("trajectory", sum->trajectory, "CSV with trajectory.csv's column names")
      ->required()
      ->check(CLI::ExistingFile);
  m->add_option("--scenario,-s", sum->scenario, "the scenario it ran (disturbances, dt)")
      ->required()
      ->check(CLI::ExistingFile);
  m->add_option("--out,-o", sum->out, "write the JSON here (default: standard output)");
  whenParsed(m, sum, run, &summarize);

  auto pa = std::make_shared<PathArgs>();
  CLI::App* p = app.add_subcommand(
      "path", "print a path scenario's junction poses (x,y,heading), or its polyline with --step");
  p->add_option("scenario", pa->scenario, "scenario YAML with a path command")
      ->required()
      ->check(CLI::ExistingFile);
  p->add_option("--step", pa->step, "points every STEP metres instead [m]")
      ->check(CLI::PositiveNumber);
  whenParsed(p, pa, run, &path);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "oddrive: offset-differential robot scenarios (kinematics, compensation, "
      "driving strategies)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("oddrive ") + ODD_VERSION);
  Runner run;
  app.add_subcommand("help", "print this help")->callback([&] {
    run = [&] {
      std::cout << app.get_formatter()->make_help(&app, "oddrive", CLI::AppFormatMode::Normal);
      return 0;
    };
  });
  addSubcommands(app, &run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // A missing file, an unknown model or flag is a configuration error too: exit 2, not
    // CLI11's own codes (105 for a failed check); --help is success.
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    return run ? run() : 0;
  } catch (const odd::config::Error& e) {
    std::fprintf(stderr, "oddrive: configuration error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "oddrive: error: %s\n", e.what());
    return 1;
  }
}
