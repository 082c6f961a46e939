#include "offset_diff_drive/params.h"

#include <cmath>
#include <filesystem>
#include <functional>
#include <set>
#include <sstream>
#include <vector>

#include "offset_diff_drive/config/schema.h"
#include "yaml_util.h"

namespace odd {

void requirePositive(double value, const char* where, const char* name) {
  if (!(value > 0.0 && std::isfinite(value))) {
    throw config::Error(std::string(where) + ": '" + name + "' must be finite and > 0, got " +
                        std::to_string(value));
  }
}

void requireNonNegative(double value, const char* where, const char* name) {
  if (!(value >= 0.0 && std::isfinite(value))) {
    throw config::Error(std::string(where) + ": '" + name + "' must be finite and >= 0, got " +
                        std::to_string(value));
  }
}
namespace {

enum class Rule { kPositive, kNonNegative, kFinite };

struct Field {
  const char* key;
  double RobotParams::*member;
  Rule rule;
  bool required;
};

const std::vector<Field>& fields() {
  static const std::vector<Field> kFields = {
      {"R", &RobotParams::R, Rule::kPositive, true},
      {"d1", &RobotParams::d1, Rule::kPositive, true},
      {"d2", &RobotParams::d2, Rule::kPositive, true},
      {"d3", &RobotParams::d3, Rule::kPositive, true},
      {"d4", &RobotParams::d4, Rule::kPositive, true},
      {"Rc", &RobotParams::Rc, Rule::kPositive, true},
      {"m_b", &RobotParams::m_b, Rule::kPositive, true},
      {"I_b", &RobotParams::I_b, Rule::kPositive, true},
      {"x_g", &RobotParams::x_g, Rule::kFinite, true},
      {"m_w", &RobotParams::m_w, Rule::kPositive, true},
      {"I_w_ax", &RobotParams::I_w_ax, Rule::kPositive, true},
      {"I_w_rad", &RobotParams::I_w_rad, Rule::kPositive, true},
      {"m_p", &RobotParams::m_p, Rule::kPositive, true},
      {"I_p", &RobotParams::I_p, Rule::kPositive, true},
      {"m_cf", &RobotParams::m_cf, Rule::kPositive, true},
      {"I_cf", &RobotParams::I_cf, Rule::kPositive, true},
      {"m_cw", &RobotParams::m_cw, Rule::kPositive, true},
      {"I_cw_ax", &RobotParams::I_cw_ax, Rule::kPositive, true},
      {"I_cw_rad", &RobotParams::I_cw_rad, Rule::kPositive, true},
      {"h_chassis", &RobotParams::h_chassis, Rule::kPositive, false},
      {"h_platform", &RobotParams::h_platform, Rule::kPositive, false},
      {"h_caster_swivel", &RobotParams::h_caster_swivel, Rule::kPositive, false},
      {"h_payload", &RobotParams::h_payload, Rule::kPositive, false},
      {"payload_mass", &RobotParams::payload_mass, Rule::kNonNegative, false},
      {"payload_x", &RobotParams::payload_x, Rule::kFinite, false},
      {"payload_y", &RobotParams::payload_y, Rule::kFinite, false},
      {"wheel_speed_max", &RobotParams::wheel_speed_max, Rule::kPositive, false},
      {"platform_speed_max", &RobotParams::platform_speed_max, Rule::kPositive, false},
      {"wheel_torque_max", &RobotParams::wheel_torque_max, Rule::kPositive, false},
      {"platform_torque_max", &RobotParams::platform_torque_max, Rule::kPositive, false},
      {"mu", &RobotParams::mu, Rule::kPositive, false},
      {"friction_wheel", &RobotParams::friction_wheel, Rule::kNonNegative, false},
      {"friction_platform", &RobotParams::friction_platform, Rule::kNonNegative, false},
      {"friction_caster_fork", &RobotParams::friction_caster_fork, Rule::kNonNegative, false},
      {"friction_caster_wheel", &RobotParams::friction_caster_wheel, Rule::kNonNegative, false},
      {"wheel_kp", &RobotParams::wheel_kp, Rule::kPositive, false},
      {"wheel_ki", &RobotParams::wheel_ki, Rule::kNonNegative, false},
      {"platform_kp", &RobotParams::platform_kp, Rule::kPositive, false},
      {"platform_ki", &RobotParams::platform_ki, Rule::kNonNegative, false},
  };
  return kFields;
}

// As the schemas write numbers: 2000, not 2e+03; .nan, not -nan.
std::string describe(double v) {
  return config::detail::formatNumber(v);
}

void check(const Field& f, double v) {
  // Written so that NaN fails every rule.
  bool ok = std::isfinite(v);
  const char* need = "finite";
  if (ok && f.rule == Rule::kPositive) {
    ok = v > 0.0;
    need = "finite and > 0";
  } else if (ok && f.rule == Rule::kNonNegative) {
    ok = v >= 0.0;
    need = "finite and >= 0";
  }
  if (!ok) {
    throw config::Error(std::string("parameter '") + f.key + "' = " + describe(v) + ": must be " +
                        need);
  }
}

}  // namespace

std::vector<std::pair<std::string, double>> paramValues(const RobotParams& p) {
  std::vector<std::pair<std::string, double>> out;
  for (const Field& f : fields()) out.emplace_back(f.key, p.*f.member);
  return out;
}

double RobotParams::totalMass() const {
  return m_b + 2.0 * m_w + m_p + m_cf + m_cw + payload_mass;
}

double RobotParams::platformInertia() const {
  return I_p + payload_mass * (payload_x * payload_x + payload_y * payload_y);
}

RobotParams RobotParams::withPayload(double mass, double x, double y, double height) const {
  RobotParams p = *this;
  p.payload_mass = mass;
  p.payload_x = x;
  p.payload_y = y;
  p.h_payload = height;
  p.validate();
  return p;
}

void RobotParams::validate() const {
  for (const Field& f : fields()) check(f, this->*f.member);
  // The caster contact must not reach back to the platform axis, or the support triangle
  // degenerates.
  if (!(h_caster_swivel > Rc)) {
    throw config::Error("parameters 'h_caster_swivel' = " + describe(h_caster_swivel) +
                        " and 'Rc' = " + describe(Rc) +
                        ": the caster's swivel must be above its wheel's centre");
  }
  if (!(d3 < d4)) {
    throw config::Error("parameters 'd3' = " + describe(d3) + " and 'd4' = " + describe(d4) +
                        ": the caster fork must be shorter than its offset (d3 < d4)");
  }
}

RobotParams loadParams(const std::string& path) {
  const YAML::Node root = config::loadYamlFile(path, "parameter file");
  const std::string where = path + ": ";
  if (!root.IsMap()) throw config::Error(where + "top level must be a map of key: value");

  std::set<std::string> known;
  for (const Field& f : fields()) known.insert(f.key);
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (!known.count(key)) throw config::Error(where + "unknown key '" + key + "'");
  }

  RobotParams p;
  p.name = std::filesystem::path(path).stem().string();
  try {
    for (const Field& f : fields()) {
      const YAML::Node n = root[f.key];
      if (!n) {
        if (f.required) throw config::Error(std::string("missing required key '") + f.key + "'");
        continue;
      }
      p.*f.member = yaml::asDouble(n, f.key);
    }
    p.validate();
  } catch (const config::Error& e) {
    throw config::Error(where + e.what());
  }
  return p;
}

}  // namespace odd
