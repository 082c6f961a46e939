#include "yaml_util.h"

#include <cmath>

namespace odd::yaml {

double asDouble(const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) throw config::Error("key '" + key + "' must be a number");
  try {
    return node.as<double>();
  } catch (const YAML::Exception&) {
    throw config::Error("key '" + key + "' = '" + node.Scalar() + "' is not a number");
  }
}

double finiteDouble(const YAML::Node& node, const std::string& key) {
  const double v = asDouble(node, key);
  if (!std::isfinite(v)) {
    throw config::Error("key '" + key + "' = '" + node.Scalar() + "' must be finite");
  }
  return v;
}

bool asBool(const YAML::Node& node, const std::string& key) {
  try {
    if (node.IsScalar()) return node.as<bool>();
  } catch (const YAML::Exception&) {
  }
  throw config::Error("key '" + key + "' must be true or false");
}

std::string asString(const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) throw config::Error("key '" + key + "' must be a string");
  return node.Scalar();
}

void rejectUnknownKeys(const YAML::Node& map, std::initializer_list<const char*> allowed,
                       const std::string& section) {
  if (!map.IsMap()) throw config::Error("'" + section + "' must be a map");
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    bool ok = false;
    for (const char* a : allowed) ok = ok || key == a;
    if (!ok) throw config::Error("unknown key '" + key + "' in '" + section + "'");
  }
}

YAML::Node require(const YAML::Node& map, const char* key, const std::string& section) {
  const YAML::Node n = map[key];
  if (!n)
    throw config::Error("missing required key '" + std::string(key) + "' in '" + section + "'");
  return n;
}

}  // namespace odd::yaml
