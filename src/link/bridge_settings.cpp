#include "offset_diff_drive/link/bridge_settings.h"

#include <thread>

namespace odd::bridge {

namespace rules = config::rules;

const config::Schema<Settings>& settingsSchema() {
  static const config::Schema<Settings> schema = [] {
    config::Schema<Settings> s("plc_bridge");
    s.text("plc_address", &Settings::plc_address).check(rules::ipv4())
        .doc("the PLC's IPv4 address (or plc_emulator's, physics_node's)");
    s.integer<int>("plc_port", &Settings::plc_port).range(1, 65535)
        .doc("the PLC's UDP port; it answers from this port");
    s.text("local_address", &Settings::local_address).check(rules::ipv4())
        .doc("the bridge's own IPv4 address to bind");
    s.integer<int>("local_port", &Settings::local_port).range(1, 65535)
        .doc("the bridge's own UDP port; the PLC answers to it");
    s.text("lcm_url", &Settings::lcm_url).nonEmpty().doc("LCM provider URL");
    s.include(configSchema(), [](Settings& t) { return &t.core; });
    s.integer<int>("priority", &Settings::priority).range(1, 99)
        .doc("SCHED_FIFO priority of the loop");
    s.integer<int>("cpu", &Settings::cpu).range(-1, 1023)
        .doc("the CPU to pin the loop to, one of this machine's (-1: no pinning)");
    s.integer<int>("cpu_dma_latency_us", &Settings::cpu_dma_latency_us).unit("us")
        .range(-1, 100000).doc("PM QoS request on /dev/cpu_dma_latency, as cyclictest makes (-1: none)");
    s.text("realtime", &Settings::realtime).choices({"required", "best_effort"})
        .doc("required: refuse to run without SCHED_FIFO and mlockall; best_effort: warn and run");
    s.text("channel_command", &Settings::channel_command).check(rules::lcmChannel())
        .doc("LCM channel of axis_command_t (in)");
    s.text("channel_feedback", &Settings::channel_feedback).check(rules::lcmChannel())
        .doc("LCM channel of axis_feedback_t (out)");
    s.text("channel_status", &Settings::channel_status).check(rules::lcmChannel())
        .doc("LCM channel of bridge_status_t (out)");
    s.rule([](const Settings& t) -> std::string {
      const int cpus = static_cast<int>(std::thread::hardware_concurrency());
      if (t.cpu >= 0 && cpus > 0 && t.cpu >= cpus) {
        return "'cpu' = " + std::to_string(t.cpu) + " is not a CPU of this machine (CPUs 0 to " +
               std::to_string(cpus - 1) + ", or -1 for none)";
      }
      return "";
    });
    s.rule([](const Settings& t) -> std::string {
      const std::string names[] = {t.channel_command, t.channel_feedback, t.channel_status};
      if (names[0] == names[1] || names[0] == names[2] || names[1] == names[2]) {
        return "'channel_command', 'channel_feedback' and 'channel_status' must differ";
      }
      return "";
    });
    return s;
  }();
  return schema;
}

Settings loadSettings(const std::string& file, const FlagValues& flags) {
  const config::Schema<Settings>& schema = settingsSchema();
  Settings s;
  if (!file.empty()) {
    YAML::Node doc;
    try {
      doc = YAML::LoadFile(file);
    } catch (const YAML::Exception& e) {
      throw ConfigError("plc_bridge: " + file + ": " + e.what());
    }
    schema.apply(doc, &s, file);
  }
  for (const auto& [key, values] : flags) {
    std::string flag = "--" + key;
    for (char& c : flag) c = c == '_' ? '-' : c;
    YAML::Node v;
    if (values.size() == 1 && schema.field(key) && schema.field(key)->type.find("numbers") ==
                                                       std::string::npos) {
      v = YAML::Node(values[0]);
    } else {
      v = YAML::Node(YAML::NodeType::Sequence);
      for (const std::string& x : values) v.push_back(x);
    }
    schema.applyKey(key, v, &s, flag);
  }
  schema.validate(s);
  return s;
}

}  // namespace odd::bridge
