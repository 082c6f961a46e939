#include "offset_diff_drive/simulation.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "offset_diff_drive/stability.h"

namespace odd {
namespace {

std::string at(double t) {
  std::ostringstream os;
  os << "t = " << t << " s";
  return os.str();
}

}  // namespace

SimulationResult simulate(const Scenario& sc, const RobotParams& p) {
  if (sc.model != "kinematic") {
    throw ConfigError("scenario '" + sc.name + "': model '" + sc.model +
                      "' is not available in this build (models: kinematic)");
  }
  std::unique_ptr<CommandSource> source = sc.makeSource(p);
  Configuration c = sc.initialConfiguration(p);
  const double dt = sc.dt;
  const double t_max = sc.max_duration > 0.0 ? sc.max_duration : 1.5 * source->duration() + 1.0;

  SimulationResult res;
  res.samples.reserve(static_cast<size_t>(std::ceil(source->duration() / dt)) + 2);
  Vec2 v_last = Vec2::Zero();
  double gamma = kPi, gamma_goal = kPi;  // held while stopped
  for (long k = 0;; ++k) {
    const double t = k * dt;
    const bool running = t < source->duration() - 1e-9 && t < t_max;
    Sample s;
    s.t = t;
    s.q = c;
    if (running) {
      s.cmd = source->next(t, c, v_last);
      for (const Hit& h : sc.hits) {
        if (h.activeAt(t)) s.cmd.v += h.v;
      }
      if (!s.cmd.v.allFinite() || !std::isfinite(s.cmd.wp) || !std::isfinite(s.cmd.omega)) {
        throw SimulationError("non-finite command at " + at(t));
      }
      const double tc = c.thetaC();
      const Compensated comp = compensate(sc.compensation, p.d1, tc, s.cmd.v, s.cmd.omega);
      const LimitedTwist lim = limitTwist(p, tc, Vector3(comp.v.x(), comp.v.y(), s.cmd.wp));
      s.v = lim.twist.head<2>();
      s.wp = lim.twist[2];
      s.limit_scale = lim.scale;
      s.compensation = comp.status;
      s.qd = ratesFromAxes(p, c, lim.axis_rates);
      // The speed limits scale uniformly, so v keeps the direction compensation gave it.
      if (comp.status != CompensationStatus::kStopped && lim.scale > 0.0) {
        s.moving = true;
        gamma = comp.gamma_out;
        gamma_goal = comp.gamma_goal;
        s.region = classify(gamma);
      }
      v_last = s.v;
    }
    s.gamma = gamma;
    s.gamma_goal = gamma_goal;
    s.tipover_margin = tipoverMargin(p, c);
    s.path_error = source->referenceError(t, c.p());
    res.samples.push_back(s);
    if (!running) break;
    c = stepAxes(p, c, s.qd.head<3>(), dt);
    if (!c.q.allFinite()) throw SimulationError("non-finite state at " + at(t + dt));
  }
  res.summary = summarize(sc, p, res.samples);
  res.summary.source = source->stats();
  res.reference = source->referencePolyline();
  return res;
}

Summary summarize(const Scenario& sc, const RobotParams& p, const std::vector<Sample>& samples) {
  Summary m;
  m.scenario = sc.name;
  m.model = sc.model;
  m.params = p.name;
  m.dt = sc.dt;
  m.steps = static_cast<int>(samples.size()) - 1;
  if (samples.empty()) return m;
  m.duration = samples.back().t;
  m.theta_c_initial = samples.front().q.thetaC();
  m.theta_c_final = samples.back().q.thetaC();
  m.final_path_error = samples.back().path_error;
  m.min_tipover_margin = samples.front().tipover_margin;
  m.pull_throughout = true;
  for (const Sample& s : samples) {
    m.max_path_error = std::max(m.max_path_error, s.path_error);
    m.min_tipover_margin = std::min(m.min_tipover_margin, s.tipover_margin);
    m.min_limit_scale = std::min(m.min_limit_scale, s.limit_scale);
    m.max_constraint_residual = std::max(m.max_constraint_residual,
                                         (constraintMatrix(p, s.q) * s.qd).cwiseAbs().maxCoeff());
    if (isApplied(s.compensation)) ++m.compensated_steps;
    if (s.compensation == CompensationStatus::kTurnTooTight) ++m.turn_too_tight_steps;
    if (!s.moving) continue;
    if (s.region == Region::kPull) {
      if (!m.t_first_pull) m.t_first_pull = s.t;
      m.max_abs_gamma_err = std::max(m.max_abs_gamma_err, std::abs(s.gammaErr()));
    } else if (m.t_first_pull) {
      m.pull_throughout = false;
      if (!m.t_left_pull) m.t_left_pull = s.t;
    }
  }
  m.pull_throughout = m.pull_throughout && m.t_first_pull.has_value();

  std::optional<double> undisturbed;
  for (size_t i = 0; i < sc.hits.size(); ++i) {
    const Hit& h = sc.hits[i];
    const double end = i + 1 < sc.hits.size() ? sc.hits[i + 1].start : m.duration + sc.dt;
    HitReport r;
    r.start = h.start;
    r.duration = h.duration;
    std::optional<double> last_outside;  // last time off by more than kHeadingRecovered
    for (const Sample& s : samples) {
      if (s.t < h.start - 1e-9 || s.t >= end - 1e-9) continue;
      if (!undisturbed) undisturbed = s.q.thetaC();
      const double dev = std::abs(s.q.thetaC() - *undisturbed);
      r.max_deviation = std::max(r.max_deviation, dev);
      r.final_deviation = dev;
      if (dev > kHeadingRecovered) last_outside = s.t;
    }
    const double hit_end = h.start + h.duration;
    if (!last_outside || *last_outside < hit_end) {
      r.recovery_time = 0.0;
    } else if (*last_outside + sc.dt < end - 1e-9) {
      r.recovery_time = *last_outside + sc.dt - hit_end;
    }
    m.hits.push_back(r);
  }
  return m;
}

}  // namespace odd
