#include "yaml_util.h"

#include <cmath>
#include <filesystem>

namespace odd::yaml {

YAML::Node loadFile(const std::string& path, const char* what) {
  if (!std::filesystem::is_regular_file(path)) {
    throw ConfigError(std::string(what) + " '" + path + "' does not exist or is not a file");
  }
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": YAML syntax error: " + e.what());
  }
}

double asDouble(const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) throw ConfigError("key '" + key + "' must be a number");
  try {
    return node.as<double>();
  } catch (const YAML::Exception&) {
    throw ConfigError("key '" + key + "' = '" + node.Scalar() + "' is not a number");
  }
}

double finiteDouble(const YAML::Node& node, const std::string& key) {
  const double v = asDouble(node, key);
  if (!std::isfinite(v)) {
    throw ConfigError("key '" + key + "' = '" + node.Scalar() + "' must be finite");
  }
  return v;
}

bool asBool(const YAML::Node& node, const std::string& key) {
  try {
    if (node.IsScalar()) return node.as<bool>();
  } catch (const YAML::Exception&) {
  }
  throw ConfigError("key '" + key + "' must be true or false");
}

std::string asString(const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) throw ConfigError("key '" + key + "' must be a string");
  return node.Scalar();
}

void rejectUnknownKeys(const YAML::Node& map, std::initializer_list<const char*> allowed,
                       const std::string& section) {
  if (!map.IsMap()) throw ConfigError("'" + section + "' must be a map");
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    bool ok = false;
    for (const char* a : allowed) ok = ok || key == a;
    if (!ok) throw ConfigError("unknown key '" + key + "' in '" + section + "'");
  }
}

YAML::Node require(const YAML::Node& map, const char* key, const std::string& section) {
  const YAML::Node n = map[key];
  if (!n) throw ConfigError("missing required key '" + std::string(key) + "' in '" + section + "'");
  return n;
}

}  // namespace odd::yaml
