// The nodes' parameters (settings/*.h): every numeric key of every node just outside its range
// and at its edge; the defaults pass their own checks; compensation bands and friction patches
// malformed in every way (unknown key, missing key, wrong type, min above max) refused naming the
// key and in the units written, by every reader (drive_node, markers_node, physics_node, the
// scenario files); cfg/Drive.cfg carrying exactly the schema's ranges and defaults; unknown keys
// reported, not fatal, at the top level only; a YAML file with a key written twice refused by
// every reader, and none shipped.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "offset_diff_drive/params.h"
#include "offset_diff_drive/scenario.h"
#include "offset_diff_drive/settings/drive_node.h"
#include "offset_diff_drive/settings/other_nodes.h"
#include "test_fixtures.h"

namespace odd::settings {
namespace {

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string text(double x, bool integer) {
  if (integer) return std::to_string(static_cast<long long>(x));
  std::ostringstream os;
  os.precision(17);
  os << x;
  return os.str();
}

// A value just outside each end of f's range and, for a closed end, the end itself.
std::vector<std::pair<std::string, std::string>> probes(const config::FieldInfo& f) {
  const bool integer = f.type == "integer";
  const double lo_step = integer ? 1.0 : std::max(1e-9, std::abs(f.lo) * 1e-6);
  const double hi_step = integer ? 1.0 : std::max(1e-9, std::abs(f.hi) * 1e-6);
  std::vector<std::pair<std::string, std::string>> out;  // (outside, edge or "")
  out.push_back({text(f.lo_open ? f.lo : f.lo - lo_step, integer),
                 f.lo_open ? "" : text(f.lo, integer)});
  out.push_back({text(f.hi_open ? f.hi : f.hi + hi_step, integer),
                 f.hi_open ? "" : text(f.hi, integer)});
  return out;
}

YAML::Node value(const config::FieldInfo& f, const std::string& v) {
  if (f.type.find("numbers") == std::string::npos) return YAML::Node(v);
  YAML::Node n(YAML::NodeType::Sequence);
  for (int i = 0; i < std::stoi(f.type); ++i) n.push_back(v);
  return n;
}

// Every numeric key of the schema: refused just outside, naming the key, the value, the range
// and the origin; accepted at a closed edge. Returns how many keys it probed.
template <typename T>
int probeEveryKey(const config::Schema<T>& schema) {
  int keys = 0;
  for (const config::FieldInfo& f : schema.fields()) {
    if (f.type != "number" && f.type != "integer" && f.type.find("numbers") == std::string::npos) {
      continue;
    }
    EXPECT_TRUE(std::isfinite(f.lo) && std::isfinite(f.hi)) << f.key << " has no finite range";
    ++keys;
    for (const auto& [outside, edge] : probes(f)) {
      T t{};
      YAML::Node doc;
      doc[f.key] = value(f, outside);
      try {
        schema.apply(doc, &t, "test.yaml");
        ADD_FAILURE() << schema.section() << ": " << f.key << " = " << outside << " accepted";
      } catch (const config::Error& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find(schema.section() + ": '" + f.key), std::string::npos) << m;
        EXPECT_NE(m.find(outside), std::string::npos) << m;
        EXPECT_NE(m.find(f.rangeText()), std::string::npos) << m;
        EXPECT_NE(m.find("test.yaml"), std::string::npos) << m;
      }
      if (!edge.empty()) {
        YAML::Node ok;
        ok[f.key] = value(f, edge);
        EXPECT_NO_THROW(schema.apply(ok, &t, "test.yaml")) << f.key << " = " << edge;
      }
    }
    YAML::Node nan;
    nan[f.key] = value(f, "nan");
    T t{};
    EXPECT_THROW(schema.apply(nan, &t, "test.yaml"), config::Error) << f.key << " = nan";
    YAML::Node word;
    word[f.key] = value(f, "abc");
    EXPECT_THROW(schema.apply(word, &t, "test.yaml"), config::Error) << f.key << " = abc";
  }
  return keys;
}

// A file written for the test, removed by the test's end.
struct TempYaml {
  explicit TempYaml(const std::string& name, const std::string& text)
      : path((std::filesystem::temp_directory_path() / name).string()) {
    std::ofstream(path) << text;
  }
  ~TempYaml() { std::filesystem::remove(path); }
  std::string path;
};

TEST(YamlFiles, AMissingFileAndASyntaxErrorNameTheFile) {
  const std::string missing = (std::filesystem::temp_directory_path() / "odd_no_such.yaml");
  test::expectRefusedNaming([&] { config::loadYamlFile(missing, "parameter set"); },
                            "parameter set '" + missing + "' does not exist");
  const TempYaml broken("odd_broken.yaml", "a: [1, 2\n");
  test::expectRefusedNaming([&] { config::loadYamlFile(broken.path, "parameter set"); },
                            broken.path + ": YAML syntax error");
}

// A key written twice would hold its first value for yaml-cpp's lookup and its second for a
// walk over the map and for PyYAML: refused, at any depth, naming both lines.
TEST(YamlFiles, AKeyWrittenTwiceIsRefusedNamingBothLines) {
  const TempYaml top("odd_twice.yaml", "R: 0.1\nd1: 0.2\nR: -1\n");
  test::expectRefusedNaming([&] { config::loadYamlFile(top.path, "parameter file"); },
                            top.path + ":3: key 'R' is written twice (first on line 1)");
  const TempYaml nested("odd_twice_nested.yaml",
                        "compensation_bands:\n"
                        "  - {speed_min: 0, speed_max: 1, offset_max_deg: 5}\n"
                        "  - speed_min: 1\n"
                        "    speed_max: 2\n"
                        "    speed_min: 3\n");
  test::expectRefusedNaming(
      [&] { config::loadYamlFile(nested.path, "parameter file"); },
      nested.path + ":5: key 'compensation_bands[1]/speed_min' is written twice (first on line 3)");
  // The same name in two maps, and a repeated value, are no repetition.
  const TempYaml fine("odd_not_twice.yaml", "a: {x: 1}\nb: {x: 1}\nc: [1, 1]\n");
  EXPECT_NO_THROW(config::loadYamlFile(fine.path, "parameter file"));
}

// Each reader of a file goes through it: the parameter set and the scenario (the bridge's and
// oddrive's drive file in their own tests).
TEST(YamlFiles, TheParameterSetAndTheScenarioReadersRefuseAKeyWrittenTwice) {
  const std::string set = readFile(ODD_SOURCE_DIR "/config/params/moby.yaml");
  const TempYaml params("odd_moby_twice.yaml", set + "\nR: -1\n");
  test::expectRefusedNaming([&] { loadParams(params.path); }, "key 'R' is written twice");
  const std::string sc = readFile(ODD_SOURCE_DIR "/config/scenarios/reversal_compensated.yaml");
  const TempYaml scenario("odd_scenario_twice.yaml", sc + "\nmodel: kinematic\n");
  test::expectRefusedNaming([&] { loadScenario(scenario.path); }, "key 'model' is written twice");
}

// Every YAML file the package ships (config/: the parameter sets, the scenarios, the nodes' own)
// is read by the one loader without a key written twice (roslaunch's rosparam, which reads the
// nodes' files, would keep the second).
TEST(YamlFiles, EveryShippedFileHasEachKeyOnce) {
  int files = 0;
  for (const auto& e :
       std::filesystem::recursive_directory_iterator(std::string(ODD_SOURCE_DIR) + "/config")) {
    if (e.path().extension() != ".yaml") continue;
    ++files;
    EXPECT_NO_THROW(config::loadYamlFile(e.path().string(), "shipped file")) << e.path();
  }
  EXPECT_GE(files, 10);
}

// A number as the schema writes it (tables, oddrive nodes, dynamic_reconfigure's values): the
// shortest text that reads back as the same double, with a point before an exponent, without
// which PyYAML (rosparam, tests/e2e) reads 1e-06 as a string.
TEST(YamlFiles, NumbersAreWrittenToReadBackTheSameAlsoInPyYaml) {
  EXPECT_EQ(config::detail::formatNumber(1e-6), "1.0e-06");
  EXPECT_EQ(config::detail::formatNumber(1e7), "10000000");
  EXPECT_EQ(config::detail::formatNumber(1e20), "1.0e+20");
  EXPECT_EQ(config::detail::formatNumber(2.5e-7), "2.5e-07");
  EXPECT_EQ(config::detail::formatNumber(0.004), "0.004");
  EXPECT_EQ(config::detail::formatNumber(100), "100");
  for (const double x : {1e-6, 2.5e-7, 0.1, 1.0 / 3.0, 3.141592653589793, 1e300, -4e-12}) {
    EXPECT_EQ(YAML::Load(config::detail::formatNumber(x)).as<double>(), x);
  }
}

// An alias within its own anchor makes a tree without end: refused, not a stack overflow.
TEST(YamlFiles, AnAliasWithinItsOwnAnchorIsRefused) {
  const TempYaml loop("odd_alias_loop.yaml", "a: &x [1, *x]\n");
  test::expectRefusedNaming([&] { config::loadYamlFile(loop.path, "parameter file"); },
                            "nests deeper than 32 levels");
}

TEST(Settings, EveryNumericKeyOfEveryNodeIsRefusedJustOutsideItsRange) {
  EXPECT_EQ(probeEveryKey(driveNodeSchema()), 35);
  EXPECT_EQ(probeEveryKey(plannerNodeSchema()), 14 + 3);  // and the dynamic bounds'
  EXPECT_EQ(probeEveryKey(markersNodeSchema()), 35 + 3);
  EXPECT_EQ(probeEveryKey(physicsNodeSchema()), 20);
  EXPECT_EQ(probeEveryKey(compensationBandSchema()), 4);
  EXPECT_EQ(probeEveryKey(frictionPatchSchema()), 6);
}

TEST(Settings, TheDefaultsPassTheirOwnChecks) {
  DriveNode d;
  d.params_file = "x";
  EXPECT_NO_THROW(driveNodeSchema().checkValues(d, "defaults"));
  PlannerNode p;
  EXPECT_NO_THROW(plannerNodeSchema().checkValues(p, "defaults"));
  EXPECT_NO_THROW(markersNodeSchema().checkValues(MarkersNode{}, "defaults"));
  EXPECT_NO_THROW(physicsNodeSchema().checkValues(PhysicsNode{}, "defaults"));
  // And the files the launch files load are exactly the schemas' keys, every value in range.
  for (const auto& [file, check] :
       std::vector<std::pair<std::string, std::function<void(const YAML::Node&)>>>{
           {"drive.yaml", [](const YAML::Node& y) { DriveNode t; driveNodeSchema().apply(y, &t, "drive.yaml"); }},
           {"planner.yaml", [](const YAML::Node& y) { PlannerNode t; plannerNodeSchema().apply(y, &t, "planner.yaml"); }},
           {"physics.yaml", [](const YAML::Node& y) { PhysicsNode t; physicsNodeSchema().apply(y, &t, "physics.yaml"); }}}) {
    SCOPED_TRACE(file);
    EXPECT_NO_THROW(check(YAML::LoadFile(std::string(ODD_SOURCE_DIR) + "/config/" + file)));
  }
}

// Issue 19: a typo inside a band crashed two nodes (ros::InvalidNameException); a band without
// offset_min_deg was accepted; min > max was reported in radians for values written in degrees.
TEST(Settings, MalformedBandsAreRefusedNamingTheKeyInTheUnitsWritten) {
  struct Case {
    const char* yaml;
    const char* words;  // in the message
  };
  const std::vector<Case> cases = {
      {"[{speed_min: 0, offset_min: -25, offset_max_deg: 25}]", "unknown key 'compensation_bands[0]/offset_min'"},
      {"[{speed_min: 0, offset_max_deg: 25}]", "missing key 'compensation_bands[0]/offset_min_deg'"},
      {"[{offset_min_deg: abc, offset_max_deg: 25}]", "'compensation_bands[0]/offset_min_deg' = abc must be a number"},
      {"[{offset_min_deg: [1], offset_max_deg: 25}]", "'compensation_bands[0]/offset_min_deg' = [1] must be a number"},
      {"[{offset_min_deg: 30, offset_max_deg: 20}]", "'offset_min_deg' = 30 deg must not exceed 'offset_max_deg' = 20 deg"},
      {"[{offset_min_deg: -200, offset_max_deg: 20}]", "is out of range: it must be in [-180, 180] deg"},
      {"[{offset_min_deg: -20, offset_max_deg: 20, speed_min: 2, speed_max: 1}]", "'speed_min' = 2 m/s must be below 'speed_max' = 1 m/s"},
      {"[5]", "'compensation_bands[0]' = 5 must be a map"},
      {"[]", "must be a list of at least 1 maps"},
      {"{offset_min_deg: -20}", "must be a list of at least 1 maps"},
  };
  auto refused = [](auto& schema, auto t, const char* yaml, const std::string& words) {
    YAML::Node doc;
    doc["compensation_bands"] = YAML::Load(yaml);
    try {
      schema.apply(doc, &t, "parameters of /node");
    } catch (const config::Error& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
      return true;
    }
    return false;
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.yaml);
    EXPECT_TRUE(refused(driveNodeSchema(), DriveNode{}, c.yaml, c.words));
    EXPECT_TRUE(refused(markersNodeSchema(), MarkersNode{}, c.yaml, c.words));
  }
  // A good one, read in degrees and kept in radians.
  DriveNode d;
  YAML::Node doc;
  doc["compensation_bands"] = YAML::Load("[{speed_min: 0.5, offset_min_deg: -10, offset_max_deg: 30}]");
  driveNodeSchema().apply(doc, &d, "test");
  ASSERT_EQ(d.compensation_bands.size(), 1u);
  EXPECT_NEAR(d.compensation_bands[0].offset_min, -10 * kPi / 180, 1e-15);
  EXPECT_EQ(d.compensation_bands[0].speed_min, 0.5);
  EXPECT_TRUE(std::isinf(d.compensation_bands[0].speed_max));
}

TEST(Settings, MalformedPatchesAreRefusedNamingTheKey) {
  const std::vector<std::pair<const char*, const char*>> cases = {
      {"[{x_min: 0, x_max: 1, y_min: 0, y_max: 1, mu: 0.1}]", "unknown key 'patches[0]/mu'"},
      {"[{x_min: 0, x_max: 1, y_min: 0, mu_rolling: 0.1}]", "missing key 'patches[0]/y_max'"},
      {"[{x_min: 0, x_max: one, y_min: 0, y_max: 1, mu_rolling: 0.1}]", "'patches[0]/x_max' = one must be a number"},
      {"[{x_min: 2, x_max: 1, y_min: 0, y_max: 1, mu_rolling: 0.1}]", "'x_min' = 2 m must not exceed 'x_max' = 1 m"},
      {"[{x_min: 0, x_max: 1, y_min: 0, y_max: 1, mu_rolling: -0.1}]", "'patches[0]/mu_rolling' = -0.1 is out of range"},
      {"[x_min]", "'patches[0]' = x_min must be a map"},
  };
  for (const auto& [yaml, words] : cases) {
    SCOPED_TRACE(yaml);
    PhysicsNode p;
    YAML::Node doc;
    doc["patches"] = YAML::Load(yaml);
    try {
      physicsNodeSchema().apply(doc, &p, "parameters of /physics_node");
      ADD_FAILURE() << "accepted";
    } catch (const config::Error& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  }
  PhysicsNode p;
  YAML::Node doc;
  doc["patches"] = YAML::Load("[{x_min: 0, x_max: 1, y_min: 0, y_max: 1, mu_rolling: 0.1}]");
  physicsNodeSchema().apply(doc, &p, "test");
  ASSERT_EQ(p.physics.patches.size(), 1u);
  EXPECT_EQ(p.physics.patches[0].mu_lateral, 0.1);  // mu_lateral defaults to mu_rolling
}

// drive_node receives LCM's UDP multicast itself (src/common/lcm_receiver.h): another provider,
// or a udpm URL LCM itself would refuse, stops it at the start, saying what is wrong.
TEST(Settings, DriveNodesLcmUrlIsAUdpmUrl) {
  for (const auto& [url, words] : std::vector<std::pair<const char*, const char*>>{
           {"file:///tmp/log.lcm", "is not a udpm:// URL"},
           {"udpm://239.255.76.67:65536?ttl=0", "the port '65536'"},
           {"udpm://10.0.0.1:7667?ttl=0", "not a multicast address"}}) {
    DriveNode d;
    YAML::Node doc;
    doc["lcm_url"] = url;
    try {
      driveNodeSchema().apply(doc, &d, "test.yaml");
      ADD_FAILURE() << url << " accepted";
    } catch (const config::Error& e) {
      EXPECT_NE(std::string(e.what()).find("'lcm_url' = " + std::string(url) +
                                           " must be udpm://GROUP:PORT[?ttl=N&recv_buf_size=B]: "),
                std::string::npos)
          << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  }
  DriveNode d;
  YAML::Node doc;
  doc["lcm_url"] = "udpm://239.255.76.67:7667?ttl=1";
  EXPECT_NO_THROW(driveNodeSchema().apply(doc, &d, "test.yaml"));
  // Its receiver hands a message to the first channel of the name: feedback and status apart.
  EXPECT_NO_THROW(driveNodeSchema().validate(d));
  d.channel_status = d.channel_feedback;
  try {
    driveNodeSchema().validate(d);
    ADD_FAILURE() << "the same channel for feedback and status accepted";
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("must differ"), std::string::npos) << e.what();
  }
}

// The scenario files read bands and patches with the same item schemas.
TEST(Settings, TheScenarioFilesReadBandsAndPatchesWithTheSameSchemas) {
  const std::string base = readFile(std::string(ODD_SOURCE_DIR) +
                                    "/config/scenarios/experiment_compensated.yaml");
  auto load = [&](const std::string& replace_from, const std::string& replace_to) {
    std::string s = base;
    const size_t at = s.find(replace_from);
    EXPECT_NE(at, std::string::npos);
    s.replace(at, replace_from.size(), replace_to);
    const std::string file = "/tmp/odd_settings_scenario.yaml";
    std::ofstream(file) << s;
    return loadScenario(file);
  };
  try {
    load("offset_min_deg: -90.0", "offset_min: -90.0");
    ADD_FAILURE();
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'compensation.region[0]/offset_min'"),
              std::string::npos)
        << e.what();
  }
  try {
    load("offset_min_deg: -90.0", "offset_min_deg: 95.0");
    ADD_FAILURE();
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'offset_min_deg' = 95 deg must not exceed"),
              std::string::npos)
        << e.what();
  }
  const Scenario sc = load("params: moby", "params: moby\nphysics:\n  patches: [{x_min: 0, x_max: 1, y_min: 0, y_max: 1, mu_rolling: 0.2}]");
  ASSERT_EQ(sc.physics.patches.size(), 1u);
  EXPECT_EQ(sc.physics.patches[0].mu_lateral, 0.2);
}

// `oddrive nodes`: each scenario's parameters for physics_node and drive_node (and for a path
// planner_node) pass the nodes' own schemas and start them as the runner starts: the same
// configuration, the same compensation, the same strategy and limits.
TEST(Settings, AScenariosNodeParametersStartTheNodesAsTheRunner) {
  int files = 0, paths = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::string(ODD_SOURCE_DIR) +
                                                           "/config/scenarios")) {
    const Scenario sc = loadScenario(e.path().string());
    const RobotParams robot = sc.robot();
    const YAML::Node doc = scenarioNodeParameters(sc, robot);
    // A payload: the set both nodes load instead of the file's, read back as the runner's robot.
    ASSERT_EQ(bool(doc["parameter_set"]), sc.payload.has_value()) << e.path();
    if (sc.payload) {
      const std::string file = (std::filesystem::temp_directory_path() / "odd_payload_set.yaml");
      YAML::Emitter out;
      out << doc["parameter_set"];
      std::ofstream(file) << out.c_str();
      const RobotParams back = loadParams(file);
      for (const auto& [key, value] : paramValues(robot)) {
        bool found = false;
        for (const auto& [k, v] : paramValues(back)) {
          if (k == key) {
            EXPECT_EQ(v, value) << key;  // bit for bit: written at full precision
            found = true;
          }
        }
        EXPECT_TRUE(found) << key;
      }
      EXPECT_GT(back.payload_mass, 0.0);
      std::filesystem::remove(file);
    }
    PhysicsNode ph;
    physicsNodeSchema().apply(doc["physics_node"], &ph, e.path().filename().string());
    const Configuration want = sc.initialConfiguration(robot);
    const Configuration got = ph.start();
    EXPECT_LT((got.q - want.q).cwiseAbs().maxCoeff(), 1e-12) << e.path();
    DriveNode dn;
    driveNodeSchema().apply(doc["drive_node"], &dn, e.path().filename().string());
    dn.params_file = sc.params_path;
    const CompensationSettings c = driveSettings(dn, robot).compensation;
    EXPECT_EQ(c.enabled, sc.compensation.enabled) << e.path();
    EXPECT_DOUBLE_EQ(c.gain, sc.compensation.gain) << e.path();
    EXPECT_DOUBLE_EQ(c.min_speed, sc.compensation.min_speed) << e.path();
    EXPECT_NEAR(c.hysteresis, sc.compensation.hysteresis, 1e-15) << e.path();
    ASSERT_EQ(c.region.bands().size(), sc.compensation.region.bands().size()) << e.path();
    for (size_t i = 0; i < c.region.bands().size(); ++i) {
      const CompensationBand &a = c.region.bands()[i], &b = sc.compensation.region.bands()[i];
      EXPECT_EQ(a.speed_min, b.speed_min);
      EXPECT_EQ(a.speed_max, b.speed_max);
      EXPECT_NEAR(a.offset_min, b.offset_min, 1e-15);
      EXPECT_NEAR(a.offset_max, b.offset_max, 1e-15);
    }
    EXPECT_NEAR(deg2rad(dn.initial_caster_deg), want.beta(), 1e-15);
    // A path: planner_node drives the scenario's strategy with its limits.
    ASSERT_EQ(static_cast<bool>(doc["planner_node"]), sc.command == CommandKind::kPath) << e.path();
    if (sc.command == CommandKind::kPath) {
      PlannerNode pn;
      plannerNodeSchema().apply(doc["planner_node"], &pn, e.path().filename().string());
      const PlannerSettings ps = plannerSettings(pn, robot);
      EXPECT_EQ(ps.strategy == PlannerSettings::Strategy::kA,
                sc.strategy == StrategyKind::kTangentArcs);
      EXPECT_EQ(ps.limits.v_max, sc.limits.v_max);
      EXPECT_EQ(ps.limits.a_max, sc.limits.a_max);
      EXPECT_EQ(ps.limits.dt, sc.dt);
      EXPECT_EQ(ps.limits.radius_margin, sc.limits.radius_margin);
      EXPECT_EQ(ps.dynamics.enabled, sc.dynamic_profile);
      if (sc.strategy == StrategyKind::kTangentArcs) {
        EXPECT_EQ(ps.replan_period, sc.replan_period);
        EXPECT_EQ(ps.lookahead, sc.lookahead);
      } else {
        EXPECT_EQ(ps.ramp_length, sc.ramp_length);
      }
      ++paths;
    }
    ++files;
  }
  EXPECT_EQ(files, 10);
  EXPECT_EQ(paths, 3);  // arcs, arcs_loaded, arcs_tangent
}

// Unknown top-level keys are reported to the caller (a node warns once); inside lists refused.
TEST(Settings, UnknownTopLevelKeysAreReportedNotFatal) {
  DriveNode d;
  std::vector<std::string> unknown;
  YAML::Node doc = YAML::Load("{compensaton_gain: 1, odom_frame_id: x, cmd_vel_timeout: 20}");
  driveNodeSchema().apply(doc, &d, "test", config::Unknown::kReport, &unknown);
  EXPECT_EQ(unknown, (std::vector<std::string>{"compensaton_gain", "odom_frame_id"}));
  EXPECT_EQ(d.cmd_vel_timeout, 20.0);  // issue 16: 20 s works as 20 s, never 10
  EXPECT_THROW(driveNodeSchema().apply(doc, &d, "test"), config::Error);
}

// cfg/Drive.cfg (dynamic_reconfigure) has exactly the reconfigurable keys, each with the
// schema's range and default: its server would otherwise clamp what the schema accepts.
TEST(Settings, DriveCfgHasTheSchemasRangesAndDefaults) {
  const std::string cfg = readFile(std::string(ODD_SOURCE_DIR) + "/cfg/Drive.cfg");
  const std::regex add(R"re(gen\.add\("(\w+)",\s*(\w+),\s*0,\s*"[^"]*",\s*([^,\)]+)(?:,\s*([^,\)]+),\s*([^,\)]+))?\))re");
  std::map<std::string, std::vector<std::string>> entries;
  for (auto it = std::sregex_iterator(cfg.begin(), cfg.end(), add); it != std::sregex_iterator(); ++it) {
    entries[(*it)[1]] = {(*it)[2], (*it)[3], (*it)[4], (*it)[5]};
  }
  const auto& keys = driveReconfigurableKeys();
  EXPECT_EQ(entries.size(), keys.size());
  const DriveNode defaults;
  for (const std::string& k : keys) {
    SCOPED_TRACE(k);
    ASSERT_TRUE(entries.count(k)) << "not in cfg/Drive.cfg";
    const auto all = driveNodeSchema().fields();  // with the defaults filled in
    const auto it = std::find_if(all.begin(), all.end(), [&](const auto& x) { return x.key == k; });
    ASSERT_NE(it, all.end());
    const config::FieldInfo* f = &*it;
    const auto& e = entries[k];
    if (f->type == "bool") {
      EXPECT_EQ(e[0], "bool_t");
      EXPECT_EQ(e[1], f->default_text == "true" ? "True" : "False");
      continue;
    }
    EXPECT_EQ(e[0], "double_t");
    EXPECT_EQ(std::stod(e[2]), f->lo);
    EXPECT_EQ(std::stod(e[3]), f->hi);
    if (f->default_text.find_first_not_of("0123456789.-e+") == std::string::npos) {
      EXPECT_EQ(std::stod(e[1]), std::stod(f->default_text));
    }
  }
}

// The drive's defaults in code (DriveSettings::defaults, which the tests and the benchmarks use)
// are the schema's: the settings drive_node makes from no parameters but the set.
TEST(Settings, TheDrivesDefaultsInCodeAreTheSchemas) {
  const RobotParams robot = test::moby();
  DriveNode n;
  n.params_file = "moby";
  const drive::DriveSettings node = driveSettings(n, robot);
  const drive::DriveSettings code = drive::DriveSettings::defaults(robot);
  EXPECT_EQ(node.compensation.enabled, code.compensation.enabled);
  EXPECT_EQ(node.compensation.gain, code.compensation.gain);
  EXPECT_NEAR(node.compensation.hysteresis, code.compensation.hysteresis, 1e-15);
  ASSERT_EQ(node.compensation.region.bands().size(), code.compensation.region.bands().size());
  for (size_t i = 0; i < node.compensation.region.bands().size(); ++i) {
    const CompensationBand &a = node.compensation.region.bands()[i],
                           &b = code.compensation.region.bands()[i];
    EXPECT_NEAR(a.offset_min, b.offset_min, 1e-15);
    EXPECT_NEAR(a.offset_max, b.offset_max, 1e-15);
    EXPECT_EQ(a.speed_min, b.speed_min);
    EXPECT_EQ(a.speed_max, b.speed_max);
  }
  EXPECT_EQ(node.wheel_speed_max, code.wheel_speed_max);
  EXPECT_EQ(node.platform_speed_max, code.platform_speed_max);
  EXPECT_EQ(node.accel_max, code.accel_max);
  EXPECT_EQ(node.mux.cmd_vel_timeout, code.mux.cmd_vel_timeout);
  EXPECT_EQ(node.mux.setpoint_timeout, code.mux.setpoint_timeout);
  EXPECT_EQ(node.odometry.velocity_window, code.odometry.velocity_window);
  EXPECT_EQ(node.dynamics.enabled, code.dynamics.enabled);
  EXPECT_EQ(node.dynamics.torque_fraction, code.dynamics.torque_fraction);
  EXPECT_EQ(node.dynamics.traction_use, code.dynamics.traction_use);
  EXPECT_EQ(node.dynamics.margin, code.dynamics.margin);
}

// docs/ros.md's tables are the schemas' own (oddrive parameters NODE), so the page cannot drift.
TEST(Settings, TheRosPageHasEachNodesTable) {
  const std::string doc = readFile(std::string(ODD_SOURCE_DIR) + "/docs/ros.md");
  const std::vector<std::pair<std::string, std::string>> tables = {
      {"drive_node", driveNodeSchema().markdown()},
      {"planner_node", plannerNodeSchema().markdown()},
      {"markers_node", markersOwnParameters()},
      {"physics_node", physicsNodeSchema().markdown()}};
  for (const auto& [node, table] : tables) {
    SCOPED_TRACE(node);
    const std::string begin = "<!-- parameters of " + node + ": oddrive parameters " + node + " -->\n";
    const std::string end = "<!-- end of " + node + "'s parameters -->";
    const size_t a = doc.find(begin), b = doc.find(end);
    ASSERT_NE(a, std::string::npos);
    ASSERT_NE(b, std::string::npos);
    EXPECT_EQ(doc.substr(a + begin.size(), b - a - begin.size()), table)
        << "docs/ros.md differs from oddrive parameters " << node;
  }
}

TEST(Settings, TheDriveSettingsFollowTheParameterSet) {
  const RobotParams robot = test::moby();
  DriveNode n;
  drive::DriveSettings d = driveSettings(n, robot);
  EXPECT_EQ(d.wheel_speed_max, robot.wheel_speed_max);  // none given: the set's
  EXPECT_EQ(d.odometry.spike_rate[2], 3.0 * robot.platform_speed_max);
  n.wheel_speed_max = robot.wheel_speed_max + 1.0;
  try {
    driveSettings(n, robot);
    ADD_FAILURE();
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'wheel_speed_max'"), std::string::npos) << e.what();
  }
  PlannerNode p;
  p.v_max = robot.wheel_speed_max * robot.R * 1.01;
  EXPECT_THROW(plannerSettings(p, robot), config::Error);
}

}  // namespace
}  // namespace odd::settings
