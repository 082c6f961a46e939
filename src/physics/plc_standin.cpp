#include "offset_diff_drive/physics/plc_standin.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace odd::physics {

void StandinSettings::validate() const {
  requirePositive(deceleration, "physics_node", "deceleration");
  faults.validate("physics_node");
  const link::ReplyFaults& f = faults;
  if (f.drop_every || f.duplicate_every || f.reorder_every || f.corrupt_every ||
      f.truncate_every || f.empty_every || f.foreign_every || f.delay_ms != 0 ||
      f.silent_after >= 0) {
    throw config::Error(
        "physics_node: of the reply faults only drop_fraction and corrupt_fraction apply");
  }
}

namespace {

const StandinSettings& validated(const StandinSettings& st) {
  st.validate();
  return st;
}

}  // namespace

PlcStandin::PlcStandin(const RobotParams& p, const PhysicsSettings& s, const StandinSettings& st,
                       const Configuration& start, std::uint32_t session)
    : p_(p),
      st_(validated(st)),
      robot_(p, s, start),
      plc_(session, st.deceleration),
      link_(st.faults, "physics_node") {}

std::array<double, 3> PlcStandin::encoders() const {
  const Vector8& q = robot_.configuration().q;
  return {wheel_offset_[0] + q[kAlphaL], wheel_offset_[1] + q[kAlphaR], q[kPhi]};
}

std::size_t PlcStandin::onDatagram(std::int64_t arrival_ns, const std::uint8_t* data,
                                   std::size_t n, bool from_peer, std::uint8_t* reply) {
  if (!plc_.onDatagram(arrival_ns, data, n, from_peer)) return 0;  // counted by the receiver
  // The measurements of the latest cycle, the status after this frame, stamped with the PLC
  // clock of that cycle: the state's own time (cycles x step), not the frame's arrival, which
  // falls anywhere in the cycle and made the odometry's intervals alias by a whole step.
  link::FeedbackFrame fb = plc_.reply(arrival_ns, static_cast<std::uint32_t>(cycles_));
  fb.timestamp_ns = static_cast<std::uint64_t>(cycles_) *
                    static_cast<std::uint64_t>(std::llround(robot_.settings().step * 1e9));
  fb.position = encoders();
  const Vector8& qd = robot_.rates();
  fb.velocity = {qd[kAlphaL], qd[kAlphaR], qd[kPhi]};
  fb.torque = {torque_[0], torque_[1], torque_[2]};
  if (st_.caster_encoder) {
    fb.flags |= link::kFeedbackCasterValid;
    fb.caster_angle = wrapAngle(robot_.configuration().beta());
  } else {
    fb.caster_angle = std::nan("");  // no caster encoder
  }
  link::encode(fb, reply);
  std::vector<link::Outgoing> out;  // one frame, or none: validate() allows nothing else
  if (!link_.pass(0.0, arrival_ns, reply, link::kFeedbackSize, &out)) return 0;
  std::copy(out.front().bytes.begin(), out.front().bytes.end(), reply);
  return out.front().bytes.size();
}

AxisServos PlcStandin::drives(const std::array<double, 3>& target) {
  const std::uint32_t status = plc_.status();
  const Vector3 rate = robot_.rates().head<3>();
  // On TIMEOUT the PLC's own stop (category 1): powered while the target ramps down and until
  // the axes have stood still for kStandstillTime (the loops holding them, so that switching
  // off releases no wound-up torque), then off until the latch clears.
  if (!(status & link::kStatusTimeout)) {
    stopped_ = false;
    standstill_ = 0;
  } else if (target == std::array<double, 3>{} && rate.cwiseAbs().maxCoeff() < kStandstill) {
    standstill_ += robot_.settings().step;
    stopped_ = stopped_ || standstill_ >= kStandstillTime;
  } else {
    standstill_ = 0;
  }
  const bool powered =
      !(status & link::kStatusFault) &&
      ((status & link::kStatusEnabled) || ((status & link::kStatusTimeout) && !stopped_));
  if (!powered) {  // disabled, or at once on FAULT (category 0)
    loops_.reset();
    return AxisServos{};
  }
  return loops_.servos(p_, Vector3(target[0], target[1], target[2]));
}

void PlcStandin::step(std::int64_t now_ns) {
  const std::array<double, 3>& target = plc_.update(now_ns);
  ++cycles_;
  if (paused_) return;
  if (!robot_.healthy()) {
    torque_.setZero();
    return;
  }
  const AxisServos servos = drives(target);
  plc_.setAxesAtRest(stopped_);  // its own stop done: TIMEOUT may clear (docs/plc_protocol.md)
  const double t = robot_.time();
  for (size_t i = 0; i < forces_.size();) {
    TimedForce& f = forces_[i];
    if (t >= f.until) {
      forces_.erase(forces_.begin() + static_cast<std::ptrdiff_t>(i));
      continue;
    }
    robot_.addForce(f.body, robot_.position(f.body) + f.offset, f.force);
    ++i;
  }
  robot_.step(robot_.settings().step, servos);
  torque_ = robot_.driveTorque();
  if (servos.limit != Vector3::Zero()) {
    loops_.advance(p_, servos.rate - robot_.rates().head<3>(), robot_.settings().step);
  }
  if (!robot_.healthy()) {
    torque_.setZero();
    plc_.setFaultCause(kFaultPhysicsModel);
  }
}

void PlcStandin::applyForce(const TimedForce& f) {
  if (!f.offset.allFinite() || !f.force.allFinite()) {
    throw config::Error("apply_force: the force and the offset must be finite");
  }
  if (!(f.duration > 0.0 && std::isfinite(f.duration))) {
    throw config::Error("apply_force: 'duration' must be finite and > 0");
  }
  TimedForce g = f;
  g.until = robot_.time() + f.duration;  // from the next step on
  forces_.push_back(g);
}

void PlcStandin::resetPose(const Configuration& c) {
  if (!c.q.allFinite()) throw config::Error("reset_pose: the pose must be finite");
  const std::array<double, 3> e = encoders();
  robot_.reset(c);
  wheel_offset_ = {e[0] - robot_.configuration().q[kAlphaL],
                   e[1] - robot_.configuration().q[kAlphaR]};
  loops_.reset();
  forces_.clear();
  torque_.setZero();
  plc_.setFaultCause(0);
}

StepPacer::StepPacer(std::int64_t start_ns, std::int64_t period_ns, std::int64_t max_lag_ns)
    : deadline_(start_ns + period_ns), period_(period_ns), max_lag_(max_lag_ns) {
  if (period_ns <= 0 || max_lag_ns < period_ns) {
    throw std::invalid_argument("StepPacer: needs period > 0 and max_lag >= period");
  }
}

int StepPacer::due(std::int64_t now_ns, std::int64_t* lateness_ns) {
  *lateness_ns = now_ns - deadline_;
  if (now_ns < deadline_) return 0;
  std::int64_t n = (now_ns - deadline_) / period_ + 1;
  const std::int64_t run = std::min<std::int64_t>(n, max_lag_ / period_);
  skipped_ += n - run;
  if (n > 1) ++overruns_;
  deadline_ += n * period_;
  return static_cast<int>(run);
}

}  // namespace odd::physics
