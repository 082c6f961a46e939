#include "offset_diff_drive/simulation.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "offset_diff_drive/axis_loops.h"
#include "offset_diff_drive/stability.h"

namespace odd {
namespace {

std::string at(double t) {
  std::ostringstream os;
  os << "t = " << t << " s";
  return os.str();
}

// The command pipeline of one period, shared by every model: setpoint, hits, compensation on
// the actual chassis heading, speed limits, axis rates.
struct Command {
  Setpoint cmd;
  Compensated comp;
  LimitedTwist lim;
};

// was_applied: the last period's compensation was applied (for its hysteresis).
Command command(const Scenario& sc, const RobotParams& p, CommandSource& source, double t,
                const Configuration& c, const Vec2& v_last, bool was_applied) {
  Command out;
  out.cmd = source.next(t, c, v_last);
  for (const Hit& h : sc.hits) {
    if (h.activeAt(t)) out.cmd.v += h.v;
  }
  if (!out.cmd.v.allFinite() || !std::isfinite(out.cmd.wp) || !std::isfinite(out.cmd.omega)) {
    throw SimulationError("non-finite command at " + at(t));
  }
  const double tc = c.thetaC();
  out.comp = compensate(sc.compensation, p.d1, tc, out.cmd.v, out.cmd.omega, was_applied);
  out.lim = limitTwist(p, tc, Vector3(out.comp.v.x(), out.comp.v.y(), out.cmd.wp));
  return out;
}

void recordCommand(Sample& s, const Command& k) {
  s.cmd = k.cmd;
  s.v = k.lim.twist.head<2>();
  s.wp = k.lim.twist[2];
  s.limit_scale = k.lim.scale;
  s.compensation = k.comp.status;
}

// Friction plus the impacts active at t, as generalised forces.
Vector8 externalForces(const Scenario& sc, const RobotParams& p, double t, const Configuration& c,
                       const Vector8& qd) {
  Vector8 q = jointFriction(p, qd);
  for (const Impact& im : sc.impacts) {
    if (im.activeAt(t)) q += generalizedForce(p, c, im.point, im.forceAt(c));
  }
  return q;
}

void recordObservation(Sample& s, const Vector3& tau, const PlantObservation& o) {
  const ContactForces& f = o.contact;
  s.tau = tau;
  s.contact_force = {f.left.norm(), f.right.norm(), f.caster.norm()};
  s.friction_demand = f.friction_demand;
  s.traction_use_max = f.traction_use_max;
  s.normal_load = f.normal;
  s.slip = o.slip;
  s.lifted = o.lifted;
  s.kinetic_energy = o.kinetic_energy;
}

// The inverse model's row: torques and multipliers for the kinematic motion.
void recordDynamics(Sample& s, const RobotParams& p, const Vector3& tau, const Vector5& lambda) {
  const Support sup = support(p, s.q);
  s.tipover_margin = sup.tipoverMargin();
  PlantObservation o;
  o.contact = contactForces(p, s.q, lambda, sup);
  o.kinetic_energy = kineticEnergy(p, s.q, s.qd);
  recordObservation(s, tau, o);
}

double commandDuration(const Scenario& sc, const CommandSource& source) {
  return sc.max_duration > 0.0 ? std::min(sc.max_duration, source.duration()) : source.duration();
}

// The axis rates of the period: the pipeline's, or what the filter makes of them after the last
// period's (previous); s records the change and the velocity it gives.
Vector3 filterRates(const RateFilter& filter, const RobotParams& p, const Configuration& c,
                    const Vector3& previous, const Vector3& next, double dt, Sample& s) {
  if (!filter) return next;
  const FilteredRates f = filter(c, previous, next, dt);
  if (!f.rates.allFinite()) throw SimulationError("non-finite filtered axis rates at " + at(s.t));
  s.rate_limited = f.limited;
  if (f.limited) {
    const Vector8 qd = ratesFromAxes(p, c, f.rates);
    s.v = Vec2(qd[kX], qd[kY]);
    s.wp = qd[kThetaP];
  }
  return f.rates;
}

// The last period's rates were held back by a filter and are not zero yet.
bool lagging(const std::vector<Sample>& samples, const Vector3& commanded) {
  return !samples.empty() && samples.back().rate_limited &&
         commanded.cwiseAbs().maxCoeff() > 1e-9;
}

// Kinematic model: exact per-period steps with the axis rates held.
std::vector<Sample> runKinematic(const Scenario& sc, const RobotParams& p, CommandSource& source,
                                 const RateFilter& filter) {
  Configuration c = sc.initialConfiguration(p);
  const double dt = sc.dt;
  const double t_max = sc.max_duration > 0.0 ? sc.max_duration : 1.5 * source.duration() + 1.0;
  std::vector<Sample> samples;
  samples.reserve(static_cast<size_t>(std::ceil(source.duration() / dt)) + 2);
  Vec2 v_last = Vec2::Zero();
  Vector3 commanded = Vector3::Zero();  // the axis rates of the period before
  double gamma = kPi, gamma_goal = kPi;  // held while stopped
  bool applied = false;
  for (long k = 0;; ++k) {
    const double t = k * dt;
    // A filter that held the rates back may leave the axes moving when the command has ended:
    // the run goes on, with the command's end (zero), until they are at rest.
    const bool running = (t < source.duration() - 1e-9 || lagging(samples, commanded)) && t < t_max;
    Sample s;
    s.t = t;
    s.q = c;
    if (running) {
      const Command cmd = command(sc, p, source, t, c, v_last, applied);
      applied = cmd.comp.applied();
      recordCommand(s, cmd);
      commanded = filterRates(filter, p, c, commanded, cmd.lim.axis_rates, dt, s);
      s.qd = ratesFromAxes(p, c, commanded);
      // The speed limits scale uniformly, so v keeps the direction compensation gave it; a
      // filter that changed the rates may have turned it.
      if (cmd.comp.status != CompensationStatus::kStopped && cmd.lim.scale > 0.0) {
        s.moving = true;
        gamma = cmd.comp.gamma_out;
        if (s.rate_limited) gamma = velocityAngle(c.thetaC(), s.v, 1e-9).value_or(gamma);
        gamma_goal = cmd.comp.gamma_goal;
        s.region = classify(gamma);
      }
      v_last = s.v;
    }
    s.gamma = gamma;
    s.gamma_goal = gamma_goal;
    s.tipover_margin = tipoverMargin(p, c);
    s.path_error = source.referenceError(t, c.p());
    samples.push_back(s);
    if (!running) break;
    c = stepAxes(p, c, s.qd.head<3>(), dt);
    if (!c.q.allFinite()) throw SimulationError("non-finite state at " + at(t + dt));
  }
  return samples;
}

// Inverse model: torques and contact forces for the kinematic motion, with the axis rates
// ramping over each period from one command to the next.
void addInverseDynamics(const Scenario& sc, const RobotParams& p, std::vector<Sample>& samples) {
  for (size_t k = 0; k < samples.size(); ++k) {
    Sample& s = samples[k];
    const Vector3 qdd_axes = k + 1 < samples.size()
                                 ? ((samples[k + 1].qd.head<3>() - s.qd.head<3>()) / sc.dt).eval()
                                 : Vector3::Zero().eval();
    const Vector8 qdd = constrainedAcceleration(p, s.q, s.qd, qdd_axes);
    const InverseSolution inv =
        inverseDynamics(p, s.q, s.qd, qdd, externalForces(sc, p, s.t, s.q, s.qd));
    recordDynamics(s, p, inv.u, inv.lambda);
  }
}

// The forward model's plant: the Lagrangian dynamics (eq. 28) stepped with the scenario's
// integrator; friction and impacts as generalised forces.
class LagrangianPlant : public Plant {
 public:
  LagrangianPlant(const Scenario& sc, const RobotParams& p, const Configuration& c)
      : sc_(sc), p_(p), c_(c), qd_(Vector8::Zero()) {}

  void step(double t, double h, const Vector3& u) override {
    const Configuration c0 = c_;
    const Vector8 qd0 = qd_;
    auto external = [this](double tt, const Configuration& cc, const Vector8& v) {
      return externalForces(sc_, p_, tt, cc, v);
    };
    // The forces at the step's start, as the row at its start shows them.
    last_ = observation(stepDynamics(p_, c_, qd_, u, t, h, sc_.integrator, external).lambda, c0,
                        qd0);
  }
  const Configuration& configuration() const override { return c_; }
  const Vector8& rates() const override { return qd_; }
  PlantObservation lastStep() const override { return last_; }
  PlantObservation unpowered(double t) override {
    const Vector8 ext = externalForces(sc_, p_, t, c_, qd_);
    return observation(forwardDynamics(p_, c_, qd_, Vector3::Zero(), ext).lambda, c_, qd_);
  }

 private:
  PlantObservation observation(const Vector5& lambda, const Configuration& c,
                               const Vector8& qd) const {
    PlantObservation o;
    o.contact = contactForces(p_, c, lambda);
    o.kinetic_energy = kineticEnergy(p_, c, qd);
    return o;
  }

  const Scenario& sc_;
  const RobotParams& p_;
  Configuration c_;
  Vector8 qd_;
  PlantObservation last_;
};

// The dynamic models: a plant (the Lagrangian one, or ODE's) stepped at dynamics_dt by the
// motors' velocity loops, commands held for dt, one row per step.
std::vector<Sample> runPlant(const Scenario& sc, const RobotParams& p, CommandSource& source,
                             Plant& plant, const RateFilter& filter) {
  const int sub = static_cast<int>(std::lround(sc.dt / sc.dynamics_dt));
  const double h = sc.dt / sub;
  std::vector<Sample> samples;
  samples.reserve(static_cast<size_t>(std::ceil(commandDuration(sc, source) / h)) + 2);
  AxisLoops loops;
  Vector3 commanded = Vector3::Zero();  // the axis rates of the period before
  double gamma = kPi, gamma_goal = kPi;  // held while stopped
  bool applied = false;
  // The fields of a row that come from the actual state.
  auto observe = [&](double t) {
    Sample s;
    s.t = t;
    s.q = plant.configuration();
    s.qd = plant.rates();
    const Vec2 v(s.qd[kX], s.qd[kY]);
    if (const std::optional<double> g = velocityAngle(s.q.thetaC(), v, 1e-6)) {
      s.moving = true;
      gamma = *g;
      s.region = classify(gamma);
    }
    s.gamma = gamma;
    s.gamma_goal = gamma_goal;
    s.path_error = source.referenceError(t, s.q.p());
    s.tipover_margin = tipoverMargin(p, s.q);
    return s;
  };
  for (long k = 0;; ++k) {
    const double t_cmd = k * sc.dt;
    // The planned duration may change when strategy A replans; a filter may leave the axes
    // commanded to move when it has ended: the run goes on until their command is zero.
    const bool filtered_on =
        lagging(samples, commanded) && t_cmd < 1.5 * commandDuration(sc, source) + 1.0;
    if (!(t_cmd < commandDuration(sc, source) - 1e-9) && !filtered_on) {  // the final state
      Sample s = observe(t_cmd);
      recordObservation(s, Vector3::Zero(), plant.unpowered(t_cmd));
      samples.push_back(s);
      break;
    }
    const Configuration c = plant.configuration();
    const Vector8 qd = plant.rates();
    const Command cmd = command(sc, p, source, t_cmd, c, Vec2(qd[kX], qd[kY]), applied);
    applied = cmd.comp.applied();
    gamma_goal = cmd.comp.gamma_goal;
    Sample first;  // the period's command as filtered, for each of its rows
    first.t = t_cmd;
    recordCommand(first, cmd);
    commanded = filterRates(filter, p, c, commanded, cmd.lim.axis_rates, sc.dt, first);
    for (int j = 0; j < sub; ++j) {
      Sample s = observe(t_cmd + j * h);
      recordCommand(s, cmd);
      s.v = first.v;
      s.wp = first.wp;
      s.rate_limited = first.rate_limited;
      const Vector3 tau = loops.torque(p, commanded - s.qd.head<3>(), h);
      plant.step(s.t, h, tau);
      recordObservation(s, tau, plant.lastStep());
      const Configuration& after = plant.configuration();
      if (!after.q.allFinite() || !plant.rates().allFinite() ||
          !std::isfinite(s.kinetic_energy) || !std::isfinite(s.friction_demand)) {
        throw SimulationError(std::string("the ") + toString(sc.model) +
                              " model diverged (non-finite state or forces) at " + at(s.t + h));
      }
      samples.push_back(s);
    }
  }
  return samples;
}

void updatePeak(Peak& peak, double value, double t) {
  if (value > peak.value) peak = {value, t};
}

}  // namespace

SimulationResult simulate(const Scenario& sc, const RobotParams& p, const PlantFactory& ode,
                          const RateFilter& filter) {
  std::unique_ptr<CommandSource> source = sc.makeSource(p);
  SimulationResult res;
  if (sc.model == Model::kForward) {
    LagrangianPlant plant(sc, p, sc.initialConfiguration(p));
    res.samples = runPlant(sc, p, *source, plant, filter);
  } else if (sc.model == Model::kOde) {
    if (!ode) throw SimulationError("the ode model is not available here (no physics library)");
    const std::unique_ptr<Plant> plant = ode(sc, p, sc.initialConfiguration(p));
    res.samples = runPlant(sc, p, *source, *plant, filter);
  } else {
    res.samples = runKinematic(sc, p, *source, filter);
    if (sc.model == Model::kInverse) addInverseDynamics(sc, p, res.samples);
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
  const double beta0 = samples.front().q.beta();
  m.pull_throughout = true;
  for (const Sample& s : samples) {
    m.max_path_error = std::max(m.max_path_error, s.path_error);
    m.min_tipover_margin = std::min(m.min_tipover_margin, s.tipover_margin);
    m.min_limit_scale = std::min(m.min_limit_scale, s.limit_scale);
    m.max_constraint_residual = std::max(m.max_constraint_residual,
                                         (constraintMatrix(p, s.q) * s.qd).cwiseAbs().maxCoeff());
    if (isApplied(s.compensation)) ++m.compensated_steps;
    if (s.compensation == CompensationStatus::kTurnTooTight) ++m.turn_too_tight_steps;
    if (s.rate_limited) ++m.rate_limited_steps;
    if (!m.t_caster_departed && std::abs(s.q.beta() - beta0) > 0.1) m.t_caster_departed = s.t;
    for (int i = 0; i < 3; ++i) updatePeak(m.peak_torque[i], std::abs(s.tau[i]), s.t);
    updatePeak(m.peak_friction_demand, s.friction_demand, s.t);
    updatePeak(m.peak_traction_use, s.traction_use_max, s.t);
    m.max_kinetic_energy = std::max(m.max_kinetic_energy, s.kinetic_energy);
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

  // Hits and impacts, in time order.
  std::vector<DisturbanceReport> events;
  for (const Hit& h : sc.hits) events.push_back({"hit", h.start, h.duration, 0, h.start, 0, {}});
  for (const Impact& im : sc.impacts) {
    events.push_back({"impact", im.start, im.duration, 0, im.start, 0, {}});
  }
  std::sort(
      events.begin(), events.end(),
      [](const DisturbanceReport& a, const DisturbanceReport& b) { return a.start < b.start; });
  std::optional<double> undisturbed;
  for (size_t i = 0; i < events.size(); ++i) {
    DisturbanceReport& r = events[i];
    const double end = i + 1 < events.size() ? events[i + 1].start : m.duration + sc.dt;
    constexpr double kNever = -1.0;  // sample times are >= 0
    double last_outside = kNever;    // last time off by more than kHeadingRecovered
    double back = kNever;            // first time within it after last_outside
    for (const Sample& s : samples) {
      if (s.t < r.start - 1e-9 || s.t >= end - 1e-9) continue;
      if (!undisturbed) undisturbed = s.q.thetaC();
      const double dev = std::abs(s.q.thetaC() - *undisturbed);
      if (dev > r.max_deviation) {
        r.max_deviation = dev;
        r.t_max_deviation = s.t;
      }
      r.final_deviation = dev;
      if (dev > kHeadingRecovered) {
        last_outside = s.t;
        back = kNever;
      } else if (back == kNever) {
        back = s.t;
      }
    }
    const double over = r.start + r.duration;
    if (last_outside < over) {
      r.recovery_time = 0.0;
    } else if (back != kNever) {
      r.recovery_time = back - over;
    }
  }
  m.disturbances = events;
  return m;
}

}  // namespace odd
