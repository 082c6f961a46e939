// dynamic_reconfigure's protocol for a node whose settings have a schema (config/schema.h):
// ~set_parameters (dynparam, rqt_reconfigure), ~parameter_descriptions and ~parameter_updates,
// latched. The descriptions are the generated ConfigType's (cfg/*.cfg, whose ranges and defaults
// a test checks against the schema); a request is applied key by key through the schema, so a
// value out of its range is refused with the schema's message, never clamped: the service
// answers with an error (dynparam exits non-zero) and the node logs why. dynamic_reconfigure's
// own Server clamps every request to the .cfg range before the node sees it, which is how a
// cmd_vel_timeout of 20 silently became 10; hence this small server of our own.
#pragma once

#include <dynamic_reconfigure/Config.h>
#include <dynamic_reconfigure/ConfigDescription.h>
#include <dynamic_reconfigure/Reconfigure.h>
#include <ros/ros.h>

#include <algorithm>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "offset_diff_drive/config/schema.h"

namespace odd::nodes {

template <typename Settings, typename ConfigType>
class Reconfigure {
 public:
  /// Applies settings that passed the schema; throws config::Error to refuse them (a value the
  /// robot forbids), and then nothing changes.
  using Apply = std::function<void(const Settings&)>;

  /// keys: the ones that may change at run time (the .cfg's parameters). current: the settings
  /// in effect, as they are to be shown (a left-out optional filled in).
  Reconfigure(ros::NodeHandle& pnh, const config::Schema<Settings>& schema,
              std::vector<std::string> keys, const Settings& current, Apply apply)
      : pnh_(pnh), schema_(schema), keys_(std::move(keys)), current_(current),
        apply_(std::move(apply)) {
    descriptions_ = pnh_.advertise<dynamic_reconfigure::ConfigDescription>(
        "parameter_descriptions", 1, /*latch=*/true);
    updates_ = pnh_.advertise<dynamic_reconfigure::Config>("parameter_updates", 1, true);
    descriptions_.publish(ConfigType::__getDescriptionMessage__());
    publish();
    service_ = pnh_.advertiseService("set_parameters", &Reconfigure::onSet, this);
  }

  /// The settings in effect changed otherwise (shown to dynparam and rqt_reconfigure).
  void update(const Settings& s) {
    std::lock_guard<std::mutex> lock(mutex_);
    current_ = s;
    publish();
  }

 private:
  bool onSet(dynamic_reconfigure::Reconfigure::Request& req,
             dynamic_reconfigure::Reconfigure::Response& res) {
    std::lock_guard<std::mutex> lock(mutex_);
    Settings next = current_;
    std::vector<std::pair<std::string, YAML::Node>> changed;
    try {
      for (const auto& b : req.config.bools) changed.push_back({b.name, YAML::Node(b.value ? "true" : "false")});
      for (const auto& i : req.config.ints) changed.push_back({i.name, YAML::Node(std::to_string(i.value))});
      for (const auto& d : req.config.doubles) {
        changed.push_back({d.name, YAML::Node(config::detail::formatNumber(d.value))});
      }
      for (const auto& s : req.config.strs) changed.push_back({s.name, YAML::Node(s.value)});
      for (const auto& [key, value] : changed) {
        if (std::find(keys_.begin(), keys_.end(), key) == keys_.end()) {
          throw config::Error(schema_.section() + ": '" + key +
                              "' cannot change at run time (dynamic_reconfigure)");
        }
        schema_.applyKey(key, value, &next, "dynamic_reconfigure");
      }
      schema_.validate(next);
      apply_(next);
    } catch (const config::Error& e) {
      // The schema's message begins with the node's name, as this line does: said once.
      std::string why = e.what();
      const std::string own = schema_.section() + ": ";
      if (why.rfind(own, 0) == 0) why.erase(0, own.size());
      ROS_ERROR("%s: reconfigure refused: %s", schema_.section().c_str(), why.c_str());
      // roscpp answers the call with the message (dynparam shows it), and logs it once more as
      // "Exception thrown while processing service call": nothing changed.
      throw;
    }
    current_ = next;
    for (const auto& [key, value] : changed) setParam(key, value);
    publish();
    res.config = message();
    return true;
  }

  // The values in effect as the .cfg's types (its description says which).
  dynamic_reconfigure::Config message() const {
    dynamic_reconfigure::Config raw;
    const dynamic_reconfigure::ConfigDescription d = ConfigType::__getDescriptionMessage__();
    for (const auto& g : d.groups) {
      for (const auto& p : g.parameters) {
        const YAML::Node v = schema_.valueOf(current_, p.name);
        if (v.IsNull()) continue;
        const std::string text = v.Scalar();
        if (p.type == "bool") {
          dynamic_reconfigure::BoolParameter b;
          b.name = p.name;
          b.value = text == "true";
          raw.bools.push_back(b);
        } else if (p.type == "int") {
          dynamic_reconfigure::IntParameter i;
          i.name = p.name;
          i.value = std::stoi(text);
          raw.ints.push_back(i);
        } else if (p.type == "double") {
          dynamic_reconfigure::DoubleParameter x;
          x.name = p.name;
          x.value = std::stod(text);
          raw.doubles.push_back(x);
        } else {
          dynamic_reconfigure::StrParameter s;
          s.name = p.name;
          s.value = text;
          raw.strs.push_back(s);
        }
      }
    }
    // Through the generated type, for the group states the clients expect beside the values.
    ConfigType c = ConfigType::__getDefault__();
    c.__fromMessage__(raw);
    dynamic_reconfigure::Config out;
    c.__toMessage__(out);
    return out;
  }

  void publish() { updates_.publish(message()); }

  void setParam(const std::string& key, const YAML::Node& v) {
    const std::string text = v.Scalar();
    if (text == "true" || text == "false") {
      pnh_.setParam(key, text == "true");
    } else {
      try {
        pnh_.setParam(key, std::stod(text));
      } catch (const std::exception&) {
        pnh_.setParam(key, text);
      }
    }
  }

  ros::NodeHandle pnh_;
  const config::Schema<Settings>& schema_;
  std::vector<std::string> keys_;
  Settings current_;
  Apply apply_;
  std::mutex mutex_;
  ros::Publisher descriptions_, updates_;
  ros::ServiceServer service_;
};

}  // namespace odd::nodes
