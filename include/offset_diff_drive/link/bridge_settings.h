// plc_bridge's configuration (docs/plc_protocol.md, "Configuration of the bridge"): the loop's
// BridgeConfig and the process's own keys (addresses, LCM, real-time set-up), one schema for
// config/bridge.yaml and the command line alike, so that both are checked by the same code,
// once, before anything starts. No sockets here.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "offset_diff_drive/config/schema.h"
#include "offset_diff_drive/link/bridge.h"

namespace odd::link {

struct BridgeSettings {
  std::string plc_address = "127.0.0.1";  ///< the PLC's IPv4 address
  int plc_port = 30001;                   ///< its UDP port (it answers from it)
  std::string local_address = "127.0.0.1";
  int local_port = 30002;  ///< the bridge's UDP port (the PLC answers to it)
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  BridgeConfig loop;            ///< the real-time loop's own keys
  int priority = 80;            ///< SCHED_FIFO priority of the loop
  int cpu = -1;                 ///< CPU to pin the loop to (-1: none)
  int cpu_dma_latency_us = 0;   ///< PM QoS request [us] (-1: none)
  std::string realtime = "best_effort";  ///< required or best_effort
  std::string channel_command = "ODD_AXIS_COMMAND";
  std::string channel_feedback = "ODD_AXIS_FEEDBACK";
  std::string channel_status = "ODD_BRIDGE_STATUS";
};

/// Every key of BridgeSettings with its type, unit, range, default and meaning.
const config::Schema<BridgeSettings>& bridgeSettingsSchema();

/// A flag's values as given on the command line: the key (with underscores) and its text (one
/// element, or one per list element).
using FlagValues = std::vector<std::pair<std::string, std::vector<std::string>>>;

/// The defaults, then the file (if not empty), then the flags, each value checked as it is read,
/// then the rules across keys. Throws config::Error naming the key, the value and its origin.
BridgeSettings loadBridgeSettings(const std::string& file, const FlagValues& flags);

}  // namespace odd::link
