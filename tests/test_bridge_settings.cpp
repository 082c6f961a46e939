// plc_bridge's configuration (docs/plc_protocol.md, "Configuration of the bridge"): every key's
// bounds, tried just outside and at the edge, in a YAML file and as a flag alike; the rules across
// keys; and the three places the ranges are written (the schema, the document's table,
// config/bridge.yaml's comments) agreeing.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "offset_diff_drive/link/bridge_settings.h"
#include "test_fixtures.h"

namespace odd::link {
namespace {

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A value just outside one end of f's range, and the edge itself when that end is closed.
struct Probe {
  std::string outside, edge;  // edge empty: the end is open (nothing at it is allowed)
};

std::string text(double x, bool integer) {
  if (integer) return std::to_string(static_cast<long long>(x));
  std::ostringstream os;
  os.precision(17);
  os << x;
  return os.str();
}

Probe low(const config::FieldInfo& f) {
  const bool integer = f.type == "integer";
  const double step = integer ? 1.0 : std::max(1e-9, std::abs(f.lo) * 1e-6);
  if (f.lo_open) return {text(f.lo, integer), ""};
  return {text(f.lo - step, integer), text(f.lo, integer)};
}

Probe high(const config::FieldInfo& f) {
  const bool integer = f.type == "integer";
  const double step = integer ? 1.0 : std::max(1e-9, std::abs(f.hi) * 1e-6);
  if (f.hi_open) return {text(f.hi, integer), ""};
  return {text(f.hi + step, integer), text(f.hi, integer)};
}

// The value as YAML: a scalar, or the same number for each element of a list of numbers.
YAML::Node value(const config::FieldInfo& f, const std::string& v) {
  if (f.type.find("numbers") == std::string::npos) return YAML::Node(v);
  YAML::Node n(YAML::NodeType::Sequence);
  for (int i = 0; i < std::stoi(f.type); ++i) n.push_back(v);
  return n;
}

FlagValues flag(const config::FieldInfo& f, const std::string& v) {
  const int n = f.type.find("numbers") == std::string::npos ? 1 : std::stoi(f.type);
  return {{f.key, std::vector<std::string>(static_cast<size_t>(n), v)}};
}

// Every numeric key with a range: just outside each end is refused in the file and as a flag,
// the message naming the key, the value and where it came from; the edge itself is accepted.
TEST(BridgeSettings, EveryKeyJustOutsideItsRangeIsRefusedInTheFileAndAsAFlag) {
  const config::Schema<BridgeSettings>& schema = bridgeSettingsSchema();
  int probed = 0;
  for (const config::FieldInfo& f : schema.fields()) {
    if (f.type == "string" || f.type == "bool") continue;
    ASSERT_TRUE(std::isfinite(f.lo) && std::isfinite(f.hi)) << f.key << " has no range";
    for (const Probe& p : {low(f), high(f)}) {
      SCOPED_TRACE(f.key + " = " + p.outside);
      BridgeSettings s;
      YAML::Node doc;
      doc[f.key] = value(f, p.outside);
      try {
        schema.apply(doc, &s, "test.yaml");
        ADD_FAILURE() << "accepted from the file";
      } catch (const config::Error& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("'" + f.key), std::string::npos) << m;
        EXPECT_NE(m.find(p.outside), std::string::npos) << m;
        EXPECT_NE(m.find("test.yaml"), std::string::npos) << m;
        EXPECT_NE(m.find(f.rangeText()), std::string::npos) << m;
      }
      try {
        loadBridgeSettings("", flag(f, p.outside));
        ADD_FAILURE() << "accepted as a flag";
      } catch (const config::Error& e) {
        std::string flag_name = "--" + f.key;
        for (char& c : flag_name) c = c == '_' ? '-' : c;
        EXPECT_NE(std::string(e.what()).find(flag_name), std::string::npos) << e.what();
      }
      if (!p.edge.empty()) {
        YAML::Node edge;
        edge[f.key] = value(f, p.edge);
        EXPECT_NO_THROW(schema.apply(edge, &s, "test.yaml")) << f.key << " = " << p.edge;
      }
      ++probed;
    }
  }
  EXPECT_EQ(probed, 2 * 15);  // the 15 numeric keys
}

TEST(BridgeSettings, StringsTheirChoicesAddressesAndChannels) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"plc_address", "1.2.3"}, {"plc_address", "256.0.0.1"}, {"local_address", "localhost"},
      {"plc_address", ""},      {"lcm_url", ""},              {"realtime", "sometimes"},
      {"channel_command", ""},  {"channel_status", "A B"},
      {"channel_feedback", std::string(64, 'X')}};
  for (const auto& [key, v] : bad) {
    EXPECT_THROW(loadBridgeSettings("", {{key, {v}}}), config::Error) << key << " = '" << v << "'";
  }
  EXPECT_NO_THROW(loadBridgeSettings("", {{"plc_address", {"10.0.0.255"}}}));
  EXPECT_NO_THROW(loadBridgeSettings("", {{"channel_feedback", {std::string(63, 'X')}}}));
  const config::TextRule ipv4 = config::rules::ipv4();
  EXPECT_EQ(ipv4.check("192.168.1.1"), "");
  EXPECT_NE(ipv4.check("1.2.3.4.5"), "");
  EXPECT_NE(ipv4.check("1..3.4"), "");
}

TEST(BridgeSettings, TheRulesAcrossKeys) {
  auto refused = [](const FlagValues& f, const std::string& words) {
    try {
      loadBridgeSettings("", f);
    } catch (const config::Error& e) {
      return std::string(e.what()).find(words) != std::string::npos;
    }
    return false;
  };
  EXPECT_TRUE(refused({{"plc_timeout", {"0.003"}}}, "'plc_timeout' = 0.003 s must be at least one period"));
  EXPECT_TRUE(refused({{"period_ms", {"20"}}, {"command_timeout", {"0.01"}}}, "command_timeout"));
  EXPECT_TRUE(refused({{"cpu", {"1023"}}}, "is not a CPU of this machine"));
  EXPECT_TRUE(refused({{"channel_status", {"ODD_AXIS_COMMAND"}}}, "must differ"));
  // The bridge receives LCM's UDP multicast itself (src/common/lcm_receiver.h).
  EXPECT_TRUE(refused(
      {{"lcm_url", {"memq://"}}},
      "'lcm_url' = memq:// must be udpm://GROUP:PORT[?ttl=N&recv_buf_size=B]: 'memq://' is not a "
      "udpm:// URL"));
  EXPECT_TRUE(refused({{"lcm_url", {"udpm://239.255.76.67:7667?ttl=256"}}}, "ttl '256'"));
  EXPECT_NO_THROW(loadBridgeSettings("", {{"cpu", {"0"}}}));
  EXPECT_NO_THROW(loadBridgeSettings("", {{"lcm_url", {"udpm://239.255.76.67:7667?ttl=1"}}}));
}

TEST(BridgeSettings, TheFileThenTheFlagsAndUnknownKeys) {
  const BridgeSettings s =
      loadBridgeSettings(ODD_SOURCE_DIR "/config/bridge.yaml",
                         {{"plc_timeout", {"0.03"}}, {"axis_limits", {"1", "2", "3"}}});
  EXPECT_EQ(s.loop.plc_timeout, 0.03);
  EXPECT_EQ(s.loop.axis_limit, (std::array<double, 3>{1, 2, 3}));
  EXPECT_EQ(s.loop.period_ns, 4'000'000);
  EXPECT_THROW(loadBridgeSettings("", {{"period_msec", {"4"}}}), config::Error);
  const std::string file = "/tmp/odd_bridge_settings_typo.yaml";
  std::ofstream(file) << "plc_port: 30001\nperiod_msec: 4\n";
  try {
    loadBridgeSettings(file, {});
    ADD_FAILURE();
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'period_msec'"), std::string::npos);
  }
  // The defaults themselves pass every check.
  EXPECT_NO_THROW(bridgeSettingsSchema().checkValues(BridgeSettings{}, "defaults"));
}

// A key written twice is refused (yaml-cpp's lookup takes the first, apply()'s walk over the
// map took the second), and a missing file is named, both as the schema's messages are.
TEST(BridgeSettings, AKeyWrittenTwiceAndAMissingFileAreRefused) {
  const std::string file = "/tmp/odd_bridge_settings_twice.yaml";
  std::ofstream(file) << "command_timeout: 0.1\nplc_port: 30001\ncommand_timeout: 0.5\n";
  test::expectRefusedNaming(
      [&] { loadBridgeSettings(file, {}); },
      "plc_bridge: " + file + ":3: key 'command_timeout' is written twice (first on line 1)");
  std::remove(file.c_str());
  test::expectRefusedNaming(
      [&] { loadBridgeSettings("/tmp/odd_no_bridge.yaml", {}); },
      "plc_bridge: the configuration '/tmp/odd_no_bridge.yaml' does not exist");
}

// The document's table is the schema's own (plc_bridge --print-schema), and config/bridge.yaml
// states every key's range beside it (a string's rule too).
TEST(BridgeSettings, TheDocumentAndTheYamlStateTheSchemasRanges) {
  const std::string doc = readFile(ODD_SOURCE_DIR "/docs/plc_protocol.md");
  const std::string begin = "<!-- the bridge's settings: plc_bridge --print-schema -->\n";
  const std::string end = "<!-- end of the bridge's settings -->";
  const size_t a = doc.find(begin), b = doc.find(end);
  ASSERT_NE(a, std::string::npos);
  ASSERT_NE(b, std::string::npos);
  EXPECT_EQ(doc.substr(a + begin.size(), b - a - begin.size()), bridgeSettingsSchema().markdown())
      << "docs/plc_protocol.md's table differs from plc_bridge --print-schema";
  std::istringstream yaml(readFile(ODD_SOURCE_DIR "/config/bridge.yaml"));
  std::map<std::string, std::string> lines;
  std::string previous_key;
  for (std::string line; std::getline(yaml, line);) {
    const size_t colon = line.find(':');
    if (!line.empty() && line[0] != '#' && line[0] != ' ' && colon != std::string::npos) {
      previous_key = line.substr(0, colon);
      lines[previous_key] = line;
    } else if (!previous_key.empty() && !line.empty() && line[0] == ' ') {
      lines[previous_key] += line;  // a comment continued on the next line
    }
  }
  for (const config::FieldInfo& f : bridgeSettingsSchema().fields()) {
    ASSERT_TRUE(lines.count(f.key)) << f.key << " is not in config/bridge.yaml";
    if (f.rangeText().empty()) continue;  // a bool
    EXPECT_NE(lines[f.key].find(f.rangeText()), std::string::npos)
        << "config/bridge.yaml does not give " << f.key << "'s range " << f.rangeText();
  }
}

}  // namespace
}  // namespace odd::link
