#include "offset_diff_drive/output.h"

#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "offset_diff_drive/config/error.h"

namespace odd {
namespace {

using File = std::unique_ptr<FILE, int (*)(FILE*)>;

File open(const std::string& path) {
  File f(std::fopen(path.c_str(), "w"), &std::fclose);
  if (!f) throw std::runtime_error("cannot write '" + path + "'");
  return f;
}

// What each trajectory.csv column sets in a Sample. phi, d_theta_c and gamma_err are derived
// (theta_c = theta_p - phi); readTrajectory takes phi from theta_c when it is absent.
using ColumnSetter = std::function<void(Sample&, double)>;

const std::map<std::string, ColumnSetter>& columnSetters() {
  static const std::map<std::string, ColumnSetter> table = [] {
    std::map<std::string, ColumnSetter> m;
    const std::pair<const char*, int> coordinates[] = {
        {"x", kX},          {"y", kY},          {"theta_p", kThetaP}, {"phi", kPhi},
        {"alpha_l", kAlphaL}, {"alpha_r", kAlphaR}, {"beta", kBeta},  {"alpha_c", kAlphaC}};
    for (const auto& [name, i] : coordinates) {
      m[name] = [i = i](Sample& s, double v) { s.q.q[i] = v; };
      m[std::string("d_") + name] = [i = i](Sample& s, double v) { s.qd[i] = v; };
    }
    m["t"] = [](Sample& s, double v) { s.t = v; };
    m["theta_c"] = m["d_theta_c"] = m["gamma_err"] = [](Sample&, double) {};  // derived
    m["cmd_vx"] = [](Sample& s, double v) { s.cmd.v.x() = v; };
    m["cmd_vy"] = [](Sample& s, double v) { s.cmd.v.y() = v; };
    m["cmd_wp"] = [](Sample& s, double v) { s.cmd.wp = v; };
    m["vx"] = [](Sample& s, double v) { s.v.x() = v; };
    m["vy"] = [](Sample& s, double v) { s.v.y() = v; };
    m["wp"] = [](Sample& s, double v) { s.wp = v; };
    m["gamma"] = [](Sample& s, double v) { s.gamma = v; };
    m["gamma_goal"] = [](Sample& s, double v) { s.gamma_goal = v; };
    m["region"] = [](Sample& s, double v) {
      s.region = v < 0 ? Region::kPull : v > 0 ? Region::kPush : Region::kNeutral;
    };
    m["tipover_margin"] = [](Sample& s, double v) { s.tipover_margin = v; };
    m["moving"] = [](Sample& s, double v) { s.moving = v != 0; };
    m["comp_active"] = [](Sample& s, double v) {
      s.compensation = v != 0 ? CompensationStatus::kApplied : CompensationStatus::kStopped;
    };
    m["limit_scale"] = [](Sample& s, double v) { s.limit_scale = v; };
    m["path_error"] = [](Sample& s, double v) { s.path_error = v; };
    m["rate_limited"] = [](Sample& s, double v) { s.rate_limited = v != 0; };
    const char* torques[] = {"tau_l", "tau_r", "tau_phi"};
    const char* contacts[] = {"left", "right", "caster"};
    for (int i = 0; i < 3; ++i) {
      m[torques[i]] = [i](Sample& s, double v) { s.tau[i] = v; };
      const std::string c = contacts[i];
      m["f_" + c] = [i](Sample& s, double v) { s.contact_force[i] = v; };
      m["n_" + c] = [i](Sample& s, double v) { s.normal_load[i] = v; };
      m["slip_" + c] = [i](Sample& s, double v) { s.slip[i] = v; };
      m["lifted_" + c] = [i](Sample& s, double v) { s.lifted[i] = v != 0; };
    }
    m["friction_demand"] = [](Sample& s, double v) { s.friction_demand = v; };
    m["traction_use_max"] = [](Sample& s, double v) { s.traction_use_max = v; };
    m["kinetic_energy"] = [](Sample& s, double v) { s.kinetic_energy = v; };
    return m;
  }();
  return table;
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

nlohmann::json optionalTime(const std::optional<double>& t) {
  return t ? nlohmann::json(*t) : nlohmann::json(nullptr);
}

}  // namespace

std::string trajectoryCsvHeader(Model model) {
  std::string h =
      "t,x,y,theta_p,theta_c,phi,alpha_l,alpha_r,beta,alpha_c,"
      "d_x,d_y,d_theta_p,d_theta_c,d_phi,d_alpha_l,d_alpha_r,d_beta,d_alpha_c,"
      "cmd_vx,cmd_vy,cmd_wp,vx,vy,wp,gamma,gamma_goal,region,tipover_margin,"
      "gamma_err,moving,comp_active,limit_scale,path_error,rate_limited";
  if (model != Model::kKinematic) {
    h += ",tau_l,tau_r,tau_phi,f_left,f_right,f_caster,friction_demand,traction_use_max,"
         "kinetic_energy";
  }
  if (model == Model::kOde) {
    h += ",n_left,n_right,n_caster,slip_left,slip_right,slip_caster,lifted_left,lifted_right,"
         "lifted_caster";
  }
  return h;
}

std::vector<Sample> readTrajectory(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw config::Error("cannot read '" + path + "'");
  std::string line;
  if (!std::getline(in, line)) throw config::Error(path + ": empty, no header row");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::vector<std::string> names = splitCsv(line);
  const auto& setters = columnSetters();
  std::vector<const ColumnSetter*> columns;
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < names.size(); ++i) {
    const auto it = setters.find(names[i]);
    if (it == setters.end()) {
      throw config::Error(path + ": unknown column '" + names[i] +
                          "' (docs/scenarios.md lists them)");
    }
    if (!index.emplace(names[i], i).second) {
      throw config::Error(path + ": column '" + names[i] + "' appears twice");
    }
    columns.push_back(&it->second);
  }
  for (const char* required : {"t", "x", "y", "theta_p", "theta_c", "beta"}) {
    if (!index.count(required)) {
      throw config::Error(path + ": required column '" + required + "' is missing");
    }
  }
  const bool has_phi = index.count("phi") > 0;
  const size_t theta_c = index.at("theta_c");
  std::vector<Sample> out;
  for (int row = 2; std::getline(in, line); ++row) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> cells = splitCsv(line);
    const std::string where = path + ": row " + std::to_string(row);
    if (cells.size() != names.size()) {
      throw config::Error(where + " has " + std::to_string(cells.size()) + " values for " +
                          std::to_string(names.size()) + " columns");
    }
    Sample s;
    double th_c = 0;
    for (size_t i = 0; i < cells.size(); ++i) {
      double v = 0;
      const char* b = cells[i].data();
      const char* e = b + cells[i].size();
      const auto r = std::from_chars(b, e, v);
      if (r.ec != std::errc() || r.ptr != e) {
        throw config::Error(where + ", column '" + names[i] + "': '" + cells[i] +
                            "' is not a number");
      }
      (*columns[i])(s, v);
      if (i == theta_c) th_c = v;
    }
    if (!has_phi) s.q.q[kPhi] = s.q.q[kThetaP] - th_c;
    out.push_back(s);
  }
  return out;
}

std::string summaryJson(const Scenario& sc, const RobotParams& p, const Summary& m) {
  nlohmann::json j;
  j["scenario"] = m.scenario;
  j["description"] = sc.description;
  j["paper_reports"] = sc.paper;
  j["model"] = toString(m.model);
  j["params"] = m.params;
  j["geometry_m"] = {{"R", p.R},   {"d1", p.d1}, {"d2", p.d2},
                     {"d3", p.d3}, {"d4", p.d4}, {"Rc", p.Rc}};
  j["dt_s"] = m.dt;
  j["steps"] = m.steps;
  j["duration_s"] = m.duration;
  j["t_first_pull_s"] = optionalTime(m.t_first_pull);
  j["t_left_pull_s"] = optionalTime(m.t_left_pull);
  j["pull_throughout"] = m.pull_throughout;
  j["max_abs_gamma_err_deg"] = rad2deg(m.max_abs_gamma_err);
  j["theta_c_initial_deg"] = rad2deg(m.theta_c_initial);
  j["theta_c_final_deg"] = rad2deg(m.theta_c_final);
  j["theta_c_change_deg"] = rad2deg(m.theta_c_final - m.theta_c_initial);
  j["max_path_error_m"] = m.max_path_error;
  j["final_path_error_m"] = m.final_path_error;
  j["min_tipover_margin_m"] = m.min_tipover_margin;
  j["compensated_steps"] = m.compensated_steps;
  j["turn_too_tight_steps"] = m.turn_too_tight_steps;
  j["rate_limited_steps"] = m.rate_limited_steps;
  j["min_limit_scale"] = m.min_limit_scale;
  j["max_constraint_residual_m_per_s"] = m.max_constraint_residual;
  j["t_caster_departed_s"] = optionalTime(m.t_caster_departed);
  j["disturbances"] = nlohmann::json::array();
  for (const DisturbanceReport& h : m.disturbances) {
    j["disturbances"].push_back({{"kind", h.kind},
                                 {"start_s", h.start},
                                 {"duration_s", h.duration},
                                 {"max_heading_deviation_deg", rad2deg(h.max_deviation)},
                                 {"t_max_heading_deviation_s", h.t_max_deviation},
                                 {"final_heading_deviation_deg", rad2deg(h.final_deviation)},
                                 {"recovery_time_s", optionalTime(h.recovery_time)}});
  }
  if (m.model != Model::kKinematic) {
    auto peak = [](const Peak& pk) { return nlohmann::json{{"value", pk.value}, {"t_s", pk.t}}; };
    j["peak_torque_left_nm"] = peak(m.peak_torque[0]);
    j["peak_torque_right_nm"] = peak(m.peak_torque[1]);
    j["peak_torque_platform_nm"] = peak(m.peak_torque[2]);
    j["peak_wheel_torque_nm"] = m.peakWheelTorque();
    j["peak_friction_demand_n"] = peak(m.peak_friction_demand);
    j["peak_traction_use"] = peak(m.peak_traction_use);
    j["max_kinetic_energy_j"] = m.max_kinetic_energy;
  }
  j["replans"] = m.source.replans;
  j["failed_replans"] = m.source.failed_replans;
  j["min_planned_radius_m"] = std::isfinite(m.source.min_planned_radius)
                                  ? nlohmann::json(m.source.min_planned_radius)
                                  : nlohmann::json(nullptr);
  return j.dump(2) + "\n";
}

// Appends numbers to a line with the shortest text that reads back to the same double.
class CsvLine {
 public:
  template <typename T>
  CsvLine& operator<<(T v) {
    if (n_ > 0) buf_[n_++] = ',';
    // Leave room for one more separator or the newline.
    const auto r = std::to_chars(buf_ + n_, buf_ + kSize - 2, v);
    if (r.ec != std::errc()) throw std::runtime_error("CSV line too long");
    n_ = static_cast<size_t>(r.ptr - buf_);
    return *this;
  }
  void write(FILE* f) {
    buf_[n_] = '\n';
    std::fwrite(buf_, 1, n_ + 1, f);
    n_ = 0;
  }

 private:
  static constexpr size_t kSize = 2048;
  char buf_[kSize];
  size_t n_ = 0;  // always <= kSize - 2
};

void writeRun(const std::string& dir, const Scenario& sc, const RobotParams& p,
              const SimulationResult& r) {
  std::filesystem::create_directories(dir);
  {
    File f = open(dir + "/trajectory.csv");
    const bool dynamic = r.summary.model != Model::kKinematic;
    std::fprintf(f.get(), "%s\n", trajectoryCsvHeader(r.summary.model).c_str());
    CsvLine line;
    for (const Sample& s : r.samples) {
      line << s.t;
      // Coordinates, then rates, in the documented order (theta_c derived: theta_p - phi).
      for (const Vector8* v : {&s.q.q, &s.qd}) {
        const Vector8& x = *v;
        line << x[kX] << x[kY] << x[kThetaP] << x[kThetaP] - x[kPhi] << x[kPhi] << x[kAlphaL]
             << x[kAlphaR] << x[kBeta] << x[kAlphaC];
      }
      line << s.cmd.v.x() << s.cmd.v.y() << s.cmd.wp << s.v.x() << s.v.y() << s.wp << s.gamma
           << s.gamma_goal << static_cast<int>(s.region) << s.tipover_margin;
      line << s.gammaErr() << (s.moving ? 1 : 0) << (isApplied(s.compensation) ? 1 : 0)
           << s.limit_scale << s.path_error << (s.rate_limited ? 1 : 0);
      if (dynamic) {
        line << s.tau[0] << s.tau[1] << s.tau[2] << s.contact_force[0] << s.contact_force[1]
             << s.contact_force[2] << s.friction_demand << s.traction_use_max << s.kinetic_energy;
      }
      if (r.summary.model == Model::kOde) {
        line << s.normal_load[0] << s.normal_load[1] << s.normal_load[2] << s.slip[0]
             << s.slip[1] << s.slip[2] << (s.lifted[0] ? 1 : 0) << (s.lifted[1] ? 1 : 0)
             << (s.lifted[2] ? 1 : 0);
      }
      line.write(f.get());
    }
    if (std::ferror(f.get())) throw std::runtime_error("error writing " + dir + "/trajectory.csv");
  }
  {
    File f = open(dir + "/reference.csv");
    std::fprintf(f.get(), "x,y\n");
    for (const Vec2& v : r.reference) std::fprintf(f.get(), "%.10g,%.10g\n", v.x(), v.y());
  }
  {
    File f = open(dir + "/summary.json");
    const std::string text = summaryJson(sc, p, r.summary);
    std::fputs(text.c_str(), f.get());
  }
}

}  // namespace odd
