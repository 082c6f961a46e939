// Private helpers for reading YAML with errors that name the key and the value.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

#include "offset_diff_drive/params.h"

namespace odd::yaml {

/// A scalar as a finite or non-finite double; non-numeric text throws config::Error naming key.
/// (Range checks are the caller's; NaN and inf are returned so that they can be reported.)
double asDouble(const YAML::Node& node, const std::string& key);

/// A finite double; NaN, inf and non-numeric text throw config::Error naming key.
double finiteDouble(const YAML::Node& node, const std::string& key);

/// A boolean (true/false); anything else throws config::Error naming key.
bool asBool(const YAML::Node& node, const std::string& key);

/// A string scalar; anything else throws config::Error naming key.
std::string asString(const YAML::Node& node, const std::string& key);

/// Throws config::Error if the map has a key outside `allowed` (a typo guard), naming the key and
/// the section.
void rejectUnknownKeys(const YAML::Node& map, std::initializer_list<const char*> allowed,
                       const std::string& section);

/// The child `key` of `map`; throws config::Error naming section and key when it is absent.
YAML::Node require(const YAML::Node& map, const char* key, const std::string& section);

}  // namespace odd::yaml
