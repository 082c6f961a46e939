// roslaunch appends `__name:=...`, `__log:=...` (and private `_param:=...` remappings) to every
// program's command line; plc_bridge and plc_emulator are not ROS nodes, so they drop them.
#pragma once

#include <string>
#include <vector>

namespace odd {

/// argv[1..] without roslaunch's `_name:=value` arguments, in order.
inline std::vector<std::string> withoutRosArguments(int argc, char** argv) {
  std::vector<std::string> out;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.size() > 2 && a[0] == '_' && a.find(":=") != std::string::npos) continue;
    out.push_back(a);
  }
  return out;
}

}  // namespace odd
