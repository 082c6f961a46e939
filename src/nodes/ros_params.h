// A node's private ROS parameters through its schema (config/schema.h, settings/*.h): the
// parameter server's values become the YAML tree a file would give, so that they are converted
// and checked by the same code as a YAML file; read once at start, a bad one refuses to start
// (exit 2, naming it), an unknown one is warned about once, naming diff_drive_controller's
// equivalent where there is one.
#pragma once

#include <ros/ros.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "offset_diff_drive/config/schema.h"
#include "offset_diff_drive/params.h"

namespace odd::nodes {

/// An XmlRpc value as YAML: numbers and booleans as they read, strings as they are, arrays and
/// structs as sequences and maps.
inline YAML::Node toYaml(XmlRpc::XmlRpcValue& v) {
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return YAML::Node(std::string(static_cast<bool>(v) ? "true" : "false"));
    case XmlRpc::XmlRpcValue::TypeInt:
      return YAML::Node(std::to_string(static_cast<int>(v)));
    case XmlRpc::XmlRpcValue::TypeDouble:
      return YAML::Node(config::detail::formatNumber(static_cast<double>(v)));
    case XmlRpc::XmlRpcValue::TypeString:
      return YAML::Node(static_cast<std::string>(v));
    case XmlRpc::XmlRpcValue::TypeArray: {
      YAML::Node n(YAML::NodeType::Sequence);
      for (int i = 0; i < v.size(); ++i) n.push_back(toYaml(v[i]));
      return n;
    }
    case XmlRpc::XmlRpcValue::TypeStruct: {
      YAML::Node n(YAML::NodeType::Map);
      for (auto it = v.begin(); it != v.end(); ++it) n[it->first] = toYaml(it->second);
      return n;
    }
    default:
      return YAML::Node(v.toXml());  // dates and binaries: no key takes them, the schema says so
  }
}

/// Every parameter under the node's private namespace, as one map.
inline YAML::Node privateParameters(const ros::NodeHandle& pnh) {
  XmlRpc::XmlRpcValue v;
  if (!ros::param::get(pnh.getNamespace(), v) || v.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
    return YAML::Node(YAML::NodeType::Map);
  }
  return toYaml(v);
}

/// What a diff_drive_controller user's parameter is called here, or why it does not apply.
inline std::string diffDriveEquivalent(const std::string& key) {
  static const std::vector<std::pair<std::string, std::string>> names = {
      {"odom_frame_id", "odom_frame"},
      {"base_frame_id", "base_frame"},
      {"enable_odom_tf", "enable_odom_tf"},
      {"cmd_vel_timeout", "cmd_vel_timeout"},
      {"publish_rate", "publish_rate"},
      {"pose_covariance_diagonal", "pose_covariance_diagonal"},
      {"twist_covariance_diagonal", "twist_covariance_diagonal"},
      {"wheel_separation", "the parameter set's d2 (params_file)"},
      {"linear/x/max_velocity", "body_forward_speed_max"},
      {"linear/x/min_velocity", "body_backward_speed_max (its magnitude)"},
      {"linear/x/max_acceleration", "body_accel_max"},
      {"linear/x/min_acceleration", "body_accel_max (one bound, both ways)"},
      {"linear/x/max_jerk", "body_jerk_max"},
      {"linear/x/min_jerk", "body_jerk_max (one bound, both ways)"},
      {"angular/z/max_velocity", "body_turn_rate_max"},
      {"angular/z/min_velocity", "body_turn_rate_max (one bound, both ways)"},
      {"angular/z/max_acceleration", "body_angular_accel_max"},
      {"angular/z/min_acceleration", "body_angular_accel_max (one bound, both ways)"},
      {"angular/z/max_jerk", "body_angular_jerk_max"},
      {"angular/z/min_jerk", "body_angular_jerk_max (one bound, both ways)"},
      {"linear/x/has_velocity_limits", "none: a limit acts when it is set"},
      {"linear/x/has_acceleration_limits", "none: a limit acts when it is set"},
      {"linear/x/has_jerk_limits", "none: a limit acts when it is set"},
      {"angular/z/has_velocity_limits", "none: a limit acts when it is set"},
      {"angular/z/has_acceleration_limits", "none: a limit acts when it is set"},
      {"angular/z/has_jerk_limits", "none: a limit acts when it is set"},
      {"wheel_radius", "the parameter set's R (params_file)"},
      {"left_wheel", "none: the joints are the URDF's (robot_description from params_file)"},
      {"right_wheel", "none: the joints are the URDF's (robot_description from params_file)"},
  };
  for (const auto& [theirs, ours] : names) {
    if (key == theirs) return ours;
  }
  return "";
}

/// The leaves of a map as "a/b/c" paths (an unknown key may be a whole namespace).
inline void leaves(const YAML::Node& v, const std::string& path, std::vector<std::string>* out) {
  if (v.IsMap() && v.size() > 0) {
    for (const auto& kv : v) leaves(kv.second, path + "/" + kv.first.as<std::string>(), out);
  } else {
    out->push_back(path);
  }
}

/// T from the node's private parameters, starting from T's defaults: each value converted and
/// range-checked by the schema, the required ones present, the rules held. Throws config::Error
/// naming the parameter; warns once about each unknown one.
template <typename T>
T loadParameters(const ros::NodeHandle& pnh, const config::Schema<T>& schema) {
  T start{};  // (made here, not as a default argument: GCC 12 then warns of its vectors)
  const YAML::Node doc = privateParameters(pnh);
  const std::string origin = "parameters of " + pnh.getNamespace();
  std::vector<std::string> unknown;
  schema.apply(doc, &start, origin, config::Unknown::kReport, &unknown);
  schema.requireKeys(doc, origin);
  schema.validate(start);
  for (const std::string& key : unknown) {
    std::vector<std::string> paths;
    leaves(doc[key], key, &paths);
    for (const std::string& p : paths) {
      const std::string same = diffDriveEquivalent(p);
      ROS_WARN("%s: unknown parameter %s/%s ignored%s%s", schema.section().c_str(),
               pnh.getNamespace().c_str(), p.c_str(),
               same.empty() ? "" : ": diff_drive_controller's name; here it is ",
               same.c_str());
    }
  }
  return start;
}

/// The robot's parameter set from the file a node's params_file names.
inline RobotParams robotParams(const std::string& file) {
  return loadParams(file);
}

/// The node's glue object, built from the node handles. A bad parameter (config::Error) is logged
/// as fatal, naming it, and gives nullptr: main() then exits with 2. Any other exception at
/// start is logged too (no exception escapes a node's main()), and gives exit code 1.
template <typename Node>
std::unique_ptr<Node> makeNode(const char* name, ros::NodeHandle& nh, ros::NodeHandle& pnh,
                               int* code) {
  try {
    return std::make_unique<Node>(nh, pnh);
  } catch (const config::Error& e) {
    const std::string what = e.what();  // the schema's messages begin with the node's name
    ROS_FATAL("%s%s", what.rfind(std::string(name) + ": ", 0) == 0 ? "" : (std::string(name) + ": ").c_str(),
              ("configuration error: " + what).c_str());
    *code = 2;
  } catch (const std::exception& e) {
    ROS_FATAL("%s: could not start: %s", name, e.what());
    *code = 1;
  }
  return nullptr;
}

}  // namespace odd::nodes
