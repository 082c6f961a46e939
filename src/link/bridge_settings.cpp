#include "offset_diff_drive/link/bridge_settings.h"

#include <thread>

#include "offset_diff_drive/link/lcm_udpm.h"

namespace odd::link {

namespace rules = config::rules;

const config::Schema<BridgeSettings>& bridgeSettingsSchema() {
  static const config::Schema<BridgeSettings> schema = [] {
    config::Schema<BridgeSettings> s("plc_bridge");
    s.text("plc_address", &BridgeSettings::plc_address)
        .check(rules::ipv4())
        .doc("the PLC's IPv4 address (or plc_emulator's, physics_node's)");
    s.integer<int>("plc_port", &BridgeSettings::plc_port)
        .range(1, 65535)
        .doc("the PLC's UDP port; it answers from this port");
    s.text("local_address", &BridgeSettings::local_address)
        .check(rules::ipv4())
        .doc("the bridge's own IPv4 address to bind");
    s.integer<int>("local_port", &BridgeSettings::local_port)
        .range(1, 65535)
        .doc("the bridge's own UDP port; the PLC answers to it");
    s.text("lcm_url", &BridgeSettings::lcm_url)
        .nonEmpty()
        .check(udpmUrlRule())
        .doc("LCM's UDP multicast (the bridge receives it without LCM's thread)");
    s.include(bridgeConfigSchema(), [](BridgeSettings& t) { return &t.loop; });
    s.integer<int>("priority", &BridgeSettings::priority)
        .range(1, 99)
        .doc("SCHED_FIFO priority of the loop");
    s.integer<int>("cpu", &BridgeSettings::cpu)
        .range(-1, 1023)
        .doc("the CPU to pin the loop to, one of this machine's (-1: no pinning)");
    s.integer<int>("cpu_dma_latency_us", &BridgeSettings::cpu_dma_latency_us)
        .unit("us")
        .range(-1, 100000)
        .doc("PM QoS request on /dev/cpu_dma_latency, as cyclictest makes (-1: none)");
    s.text("realtime", &BridgeSettings::realtime)
        .choices({"required", "best_effort"})
        .doc("required: refuse to run without SCHED_FIFO and mlockall; best_effort: warn and run");
    s.text("channel_command", &BridgeSettings::channel_command)
        .check(lcmChannelRule())
        .doc("LCM channel of axis_command_t (in)");
    s.text("channel_feedback", &BridgeSettings::channel_feedback)
        .check(lcmChannelRule())
        .doc("LCM channel of axis_feedback_t (out)");
    s.text("channel_status", &BridgeSettings::channel_status)
        .check(lcmChannelRule())
        .doc("LCM channel of bridge_status_t (out)");
    s.rule([](const BridgeSettings& t) -> std::string {
      const int cpus = static_cast<int>(std::thread::hardware_concurrency());
      if (t.cpu >= 0 && cpus > 0 && t.cpu >= cpus) {
        return "'cpu' = " + std::to_string(t.cpu) + " is not a CPU of this machine (CPUs 0 to " +
               std::to_string(cpus - 1) + ", or -1 for none)";
      }
      return "";
    });
    s.rule([](const BridgeSettings& t) {
      return distinctChannelsProblem(t.channel_command, t.channel_feedback, t.channel_status);
    });
    return s;
  }();
  return schema;
}

BridgeSettings loadBridgeSettings(const std::string& file, const FlagValues& flags) {
  const config::Schema<BridgeSettings>& schema = bridgeSettingsSchema();
  BridgeSettings s;
  if (!file.empty()) {
    YAML::Node doc;
    try {
      doc = config::loadYamlFile(file, "the configuration");
    } catch (const config::Error& e) {  // as the schema's own messages, named for the program
      throw config::Error("plc_bridge: " + std::string(e.what()));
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

}  // namespace odd::link
