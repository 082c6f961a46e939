// Reading a node's private parameters once at start-up, each checked: a wrong type or a value
// out of range throws odd::ConfigError naming the parameter and the value, and main() exits
// non-zero with it (STYLE.md: validate once, refuse to start).
#pragma once

#include <ros/ros.h>

#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "offset_diff_drive/compensation.h"
#include "offset_diff_drive/params.h"

namespace odd::nodes {

class Params {
 public:
  explicit Params(const ros::NodeHandle& pnh) : pnh_(pnh) {}

  std::string where(const std::string& name) const {
    return "parameter '" + pnh_.resolveName(name) + "'";
  }

  /// A double (an int is taken too); def when absent.
  double number(const std::string& name, double def) const {
    XmlRpc::XmlRpcValue v;
    if (!pnh_.getParam(name, v)) return def;
    return toNumber(name, v);
  }
  /// A number with lo <= value <= hi (NaN fails).
  double number(const std::string& name, double def, double lo, double hi) const {
    const double v = number(name, def);
    if (!(v >= lo && v <= hi)) {
      std::ostringstream os;
      os << where(name) << " must be in [" << lo << ", " << hi << "], got " << v;
      throw ConfigError(os.str());
    }
    return v;
  }
  bool flag(const std::string& name, bool def) const {
    XmlRpc::XmlRpcValue v;
    if (!pnh_.getParam(name, v)) return def;
    if (v.getType() != XmlRpc::XmlRpcValue::TypeBoolean) {
      throw ConfigError(where(name) + " must be true or false, got " + v.toXml());
    }
    return static_cast<bool>(v);
  }
  std::string text(const std::string& name, const std::string& def) const {
    XmlRpc::XmlRpcValue v;
    if (!pnh_.getParam(name, v)) return def;
    if (v.getType() != XmlRpc::XmlRpcValue::TypeString) {
      throw ConfigError(where(name) + " must be a string, got " + v.toXml());
    }
    return static_cast<std::string>(v);
  }
  /// One of the allowed strings.
  std::string choice(const std::string& name, const std::string& def,
                     const std::vector<std::string>& allowed) const {
    const std::string v = text(name, def);
    for (const std::string& a : allowed) {
      if (v == a) return v;
    }
    std::string list;
    for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
    throw ConfigError(where(name) + " must be one of " + list + ", got '" + v + "'");
  }
  /// A list of exactly N numbers.
  template <std::size_t N>
  std::array<double, N> numbers(const std::string& name, const std::array<double, N>& def) const {
    XmlRpc::XmlRpcValue v;
    if (!pnh_.getParam(name, v)) return def;
    if (v.getType() != XmlRpc::XmlRpcValue::TypeArray || v.size() != static_cast<int>(N)) {
      throw ConfigError(where(name) + " must be a list of " + std::to_string(N) +
                        " numbers, got " + v.toXml());
    }
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = toNumber(name, v[static_cast<int>(i)]);
    return out;
  }
  /// The raw value (for structured parameters such as lists of maps); false when absent.
  bool raw(const std::string& name, XmlRpc::XmlRpcValue* v) const { return pnh_.getParam(name, *v); }

  double toNumber(const std::string& name, XmlRpc::XmlRpcValue& v) const {
    if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble) return static_cast<double>(v);
    if (v.getType() == XmlRpc::XmlRpcValue::TypeInt) return static_cast<int>(v);
    throw ConfigError(where(name) + " must be a number, got " + v.toXml());
  }

 private:
  ros::NodeHandle pnh_;
};

/// The compensation region from a list of bands, each a map with any of speed_min, speed_max
/// [m/s], offset_min_deg, offset_max_deg [deg] (offsets from pure pull, DESIGN.md section 5);
/// `def` when the parameter is absent.
inline CompensationRegion compensationRegion(const Params& params, const std::string& name,
                                             const CompensationRegion& def) {
  XmlRpc::XmlRpcValue v;
  if (!params.raw(name, &v)) return def;
  if (v.getType() != XmlRpc::XmlRpcValue::TypeArray || v.size() == 0) {
    throw ConfigError(params.where(name) + " must be a non-empty list of bands, got " + v.toXml());
  }
  std::vector<CompensationBand> bands;
  for (int i = 0; i < v.size(); ++i) {
    XmlRpc::XmlRpcValue& b = v[i];
    const std::string at = name + "[" + std::to_string(i) + "]";
    if (b.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
      throw ConfigError(params.where(at) + " must be a map, got " + b.toXml());
    }
    CompensationBand band;
    for (auto it = b.begin(); it != b.end(); ++it) {
      const double x = params.toNumber(at + "/" + it->first, it->second);
      if (it->first == "speed_min") {
        band.speed_min = x;
      } else if (it->first == "speed_max") {
        band.speed_max = x;
      } else if (it->first == "offset_min_deg") {
        band.offset_min = deg2rad(x);
      } else if (it->first == "offset_max_deg") {
        band.offset_max = deg2rad(x);
      } else {
        throw ConfigError(params.where(at) + ": unknown key '" + it->first + "'");
      }
    }
    bands.push_back(band);
  }
  try {
    return CompensationRegion(bands);
  } catch (const ConfigError& e) {
    throw ConfigError(params.where(name) + ": " + e.what());
  }
}

/// The robot's parameter set, from the file named by the parameter `name` (required).
inline RobotParams robotParams(const Params& params, const std::string& name = "params_file") {
  const std::string file = params.text(name, "");
  if (file.empty()) {
    throw ConfigError(params.where(name) +
                      " is required: the robot's parameter YAML (config/params/*.yaml)");
  }
  return loadParams(file);
}

/// The node's glue object, built from the node handles; a bad parameter (ConfigError) is logged
/// as fatal, naming it, and gives nullptr: main() then exits with 2.
template <typename Node>
std::unique_ptr<Node> makeNode(const char* name, ros::NodeHandle& nh, ros::NodeHandle& pnh) {
  try {
    return std::make_unique<Node>(nh, pnh);
  } catch (const ConfigError& e) {
    ROS_FATAL("%s: configuration error: %s", name, e.what());
    return nullptr;
  }
}

}  // namespace odd::nodes
