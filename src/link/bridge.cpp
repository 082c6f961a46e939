#include "offset_diff_drive/link/bridge.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "offset_diff_drive/link/ramp.h"

namespace odd::link {

const config::Schema<BridgeConfig>& bridgeConfigSchema() {
  static const config::Schema<BridgeConfig> schema = [] {
    config::Schema<BridgeConfig> s("plc_bridge");
    s.number(
         "period_ms", [](const BridgeConfig& c) { return c.period_ns * 1e-6; },
         [](BridgeConfig& c, double ms) {
           c.period_ns = static_cast<std::int64_t>(std::llround(ms * 1e6));
         })
        .unit("ms")
        .range(0.5, 100.0)
        .doc("command period: one frame to the PLC per period");
    s.number("command_timeout", &BridgeConfig::command_timeout)
        .unit("s")
        .range(0.001, 10.0)
        .doc("a command older than this is stale: ramp to zero, drives kept enabled");
    s.number("feedback_timeout", &BridgeConfig::feedback_timeout)
        .unit("s")
        .range(0.001, 10.0)
        .doc("no valid feedback for this long: fault (ramp, hold, disabled; latched until reset)");
    s.number("plc_timeout", &BridgeConfig::plc_timeout)
        .unit("s")
        .range(0.001, 10.0)
        .doc("sent in every frame: the PLC stops the axes (TIMEOUT) without frames for this long");
    s.number("deceleration", &BridgeConfig::deceleration)
        .unit("rad/s^2")
        .range(0.0, 1000.0)
        .openLow()
        .doc("of the fastest axis in every ramp, the others in ratio; also the resume ramp's");
    s.number("acceleration", &BridgeConfig::acceleration)
        .unit("rad/s^2")
        .range(0.0, 10000.0)
        .openLow()
        .doc("the largest change per second of any axis while running (the last line)");
    s.numbers<3>("axis_limits", &BridgeConfig::axis_limit)
        .unit("rad/s")
        .range(0.0, 1000.0)
        .openLow()
        .doc("left, right, platform: commands beyond are rejected (range)");
    s.integer<int>("stop_periods", &BridgeConfig::stop_periods)
        .range(1, 10000)
        .doc(
            "held zero frames at least, the zero frame included, before the disable frame on "
            "SIGINT/SIGTERM");
    s.number("standstill_velocity", &BridgeConfig::standstill_velocity)
        .unit("rad/s")
        .range(0.0, 100.0)
        .openLow()
        .doc("every measured axis rate below this: at rest (a category 1 stop disables)");
    s.number("standstill_timeout", &BridgeConfig::standstill_timeout)
        .unit("s")
        .range(0.0, 10.0)
        .doc(
            "a category 1 stop disables after ceil(this / period) held frames even if not at rest");
    s.rule([](const BridgeConfig& c) -> std::string {
      const double period = c.period_ns * 1e-9;
      for (const auto& [name, v] : {std::pair<const char*, double>{"command_timeout", c.command_timeout},
                                    {"feedback_timeout", c.feedback_timeout},
                                    {"plc_timeout", c.plc_timeout}}) {
        if (!(v >= period)) {
          return std::string("'") + name + "' = " + config::detail::formatNumber(v) +
                 " s must be at least one period (period_ms " +
                 config::detail::formatNumber(period * 1e3) + ")";
        }
      }
      return "";
    });
    return s;
  }();
  return schema;
}

void BridgeConfig::validate() const {
  bridgeConfigSchema().checkValues(*this, "in effect");
}

const char* toString(CommandVerdict v) {
  switch (v) {
    case CommandVerdict::kAccepted:
      return "accepted";
    case CommandVerdict::kNonFinite:
      return "nonfinite";
    case CommandVerdict::kRange:
      return "range";
    case CommandVerdict::kBadTime:
      return "bad_time";
    case CommandVerdict::kExpired:
      return "expired";
    case CommandVerdict::kDuplicate:
      return "duplicate";
    case CommandVerdict::kOld:
      return "old";
  }
  return "unknown";
}

const char* toString(BridgeState s) {
  switch (s) {
    case BridgeState::kStarting:
      return "starting";
    case BridgeState::kRunning:
      return "running";
    case BridgeState::kStale:
      return "stale";
    case BridgeState::kFault:
      return "fault";
    case BridgeState::kStopping:
      return "stopping";
    case BridgeState::kPlcFault:
      return "plc_fault";
    case BridgeState::kDisabled:
      return "disabled";
  }
  return "unknown";
}

// ------------------------------------------------------------------------------------------
CommandFilter::CommandFilter(const BridgeConfig& c) : cfg_(c) {
  cfg_.validate();
  // Rule 11, 2 for publishers: another session once the current one is stale.
  sessions_.setSilence(static_cast<std::int64_t>(cfg_.command_timeout * 1e9));
}

CommandVerdict CommandFilter::check(AxisCommand* cmd, bool reset, std::int64_t now_ns) {
  const AxisCommand& c = *cmd;
  const CommandVerdict v = [&] {
    for (double r : c.rate) {
      if (!std::isfinite(r)) return CommandVerdict::kNonFinite;
    }
    for (int i = 0; i < 3; ++i) {
      if (!(std::abs(c.rate[i]) <= cfg_.axis_limit[i])) return CommandVerdict::kRange;
    }
    if (c.stamp_ns <= 0 || c.stamp_ns > now_ns) return CommandVerdict::kBadTime;
    if ((now_ns - c.stamp_ns) * 1e-9 > cfg_.command_timeout) return CommandVerdict::kExpired;
    if (c.session == 0) return CommandVerdict::kOld;  // no session: cannot be ordered
    std::uint64_t gaps;
    using V = link::SessionTracker<std::int64_t>::Verdict;
    switch (sessions_.check(c.session, c.sequence, c.stamp_ns, /*newer=*/false, &gaps)) {
      case V::kDuplicate:
        return CommandVerdict::kDuplicate;
      case V::kOldSession:
      case V::kOutOfOrder:
        return CommandVerdict::kOld;
      case V::kNewSession:
        ++counters_.sessions;
        break;
      case V::kAccept:
        break;
    }
    return CommandVerdict::kAccepted;
  }();
  ++counters_.by_verdict[static_cast<int>(v)];
  if (v == CommandVerdict::kAccepted) {
    if (reset) ++resets_;
    cmd->resets = resets_;
  }
  return v;
}

// ------------------------------------------------------------------------------------------
BridgeMachine::BridgeMachine(const BridgeConfig& c, std::uint32_t session)
    : cfg_(c), session_(session), receiver_(session) {
  cfg_.validate();
  if (session_ == 0) throw std::invalid_argument("bridge: the session must not be 0");
  // Rule 11, 2 on the bridge's side: another PLC session once the current one is lost.
  receiver_.setSilence(static_cast<std::int64_t>(cfg_.feedback_timeout * 1e9));
  hold_limit_ = std::max(1, static_cast<int>(std::ceil(cfg_.standstill_timeout * 1e9 /
                                                       static_cast<double>(cfg_.period_ns) - 1e-9)));
  sent_ns_.fill(-1);
}

void BridgeMachine::setState(BridgeState s, const char* why) {
  state_ = s;
  reason_ = why;
}

BridgeStatus BridgeMachine::status(std::int64_t now_ns) const {
  BridgeStatus s;
  s.time_ns = now_ns;
  s.state = state_;
  s.reason = reason_;
  s.counters = counters_;
  s.plc_session = receiver_.peerSession();
  s.plc_status = plc_status_;
  s.plc_faults = plc_faults_;
  return s;
}

void BridgeMachine::onPlcStatus(const link::FeedbackFrame& f) {
  plc_status_ = f.status;
  plc_faults_ = f.faults;
  const bool bad = f.status & (link::kStatusFault | link::kStatusTimeout);
  // The answer to our RESET: the first feedback that echoes that frame or a later one.
  if (plc_fault_ && reset_sent_ && f.echo_session == session_ &&
      static_cast<std::int32_t>(f.echo_sequence - reset_sequence_) >= 0) {
    reset_sent_ = false;
    if (!bad) {
      plc_fault_ = false;
      return;
    }
    plc_fault_reason_ = "the PLC still reports a fault after the reset";
    return;
  }
  if (bad && !plc_fault_) {
    plc_fault_ = true;
    plc_fault_reason_ = (f.status & link::kStatusFault)
                            ? "the PLC reports FAULT (see plc_faults): waiting for a reset"
                            : "the PLC reports TIMEOUT (it missed our frames): waiting for a reset";
  }
}

bool BridgeMachine::onDatagram(std::int64_t now_ns, const std::uint8_t* data, std::size_t n,
                               bool from_peer, FeedbackSample* out) {
  link::FeedbackFrame f;
  const link::Receipt r = receiver_.receive(now_ns, data, n, from_peer, &f);
  counters_.feedback = receiver_.counters();
  if (r != link::Receipt::kAccepted) return false;
  have_feedback_ = true;
  feedback_since_tick_ = true;
  last_feedback_ns_ = std::max(last_feedback_ns_, now_ns);  // a stale stamp never ages it
  measured_ = f.velocity;
  if (receiver_.newSession() && receiver_.counters().sessions > 1) plc_restarted_ = true;
  onPlcStatus(f);
  out->received_ns = now_ns;
  out->frame = f;
  out->latency_ms = -1.0;
  // The echo tells which of our frames the PLC had last; its send time gives the latency.
  const std::int64_t sent = sent_ns_[f.echo_sequence % kSentRing];
  if (f.echo_session == session_ && sent >= 0 &&
      static_cast<std::uint32_t>(sequence_ - f.echo_sequence) < kSentRing) {
    out->latency_ms = (now_ns - sent) * 1e-6;
    if (now_ns - sent > cfg_.period_ns) ++counters_.feedback_late;
  }
  return true;
}

std::uint32_t BridgeMachine::ramp(std::int64_t now_ns, double dt, bool disable_at_zero) {
  std::uint32_t flags = 0;
  ramped_ = link::rampTowardsZero(output_, cfg_.deceleration * dt);
  const bool at_zero = link::fastest(output_) == 0.0;
  if (!at_zero) {
    flags |= link::kFlagStopping;
  } else if (disable_at_zero && enabled_) {
    if (holdDone(now_ns, 1, /*need_rest=*/true)) {
      enabled_ = false;
    } else {
      flags |= link::kFlagStopping;  // zero, held enabled until the axes are at rest
    }
  } else if (ramped_) {
    flags |= link::kFlagStopping;  // the zero frame of a stop that holds enabled (stale)
  }
  if (enabled_) flags |= link::kFlagEnable;
  return flags;
}

bool BridgeMachine::atRest(std::int64_t now_ns) const {
  if (!have_feedback_ || (now_ns - last_feedback_ns_) * 1e-9 > cfg_.feedback_timeout) {
    return false;
  }
  for (const double w : measured_) {
    if (!(std::abs(w) < cfg_.standstill_velocity)) return false;
  }
  return true;
}

bool BridgeMachine::holdDone(std::int64_t now_ns, int min_held, bool need_rest) {
  held_ = true;
  if (held_frames_ >= min_held &&
      (!need_rest || atRest(now_ns) || held_frames_ >= hold_limit_)) {
    return true;
  }
  ++held_frames_;  // this frame is held
  return false;
}

void BridgeMachine::follow(double dt) {
  if (!was_running_) resuming_ = true;  // from another state: the resume ramp
  const double rate = resuming_ ? cfg_.deceleration : cfg_.acceleration;
  if (link::approach(output_, last_cmd_.rate, rate * dt)) resuming_ = false;
}

link::CommandFrame BridgeMachine::tick(std::int64_t now_ns, const AxisCommand* cmd) {
  const double dt = last_tick_ns_ < 0 ? 0.0 : (now_ns - last_tick_ns_) * 1e-9;
  last_tick_ns_ = now_ns;

  // Feedback: a period without any is missed; too long without any is the latched fault.
  if (have_feedback_) {
    if (!feedback_since_tick_) ++counters_.feedback_missed_periods;
    if ((now_ns - last_feedback_ns_) * 1e-9 > cfg_.feedback_timeout) feedback_fault_ = true;
  }
  feedback_since_tick_ = false;
  const bool feedback_ok =
      have_feedback_ && (now_ns - last_feedback_ns_) * 1e-9 <= cfg_.feedback_timeout;

  if (cmd) {
    last_cmd_ = *cmd;
    have_cmd_ = true;
    if (cmd->resets > resets_seen_) {  // several requests since the last period act once
      resets_seen_ = cmd->resets;
      if (feedback_fault_ && feedback_ok) feedback_fault_ = false;
      if (plc_fault_) reset_request_ = true;
    }
  }
  const bool fresh =
      have_cmd_ && (now_ns - last_cmd_.stamp_ns) * 1e-9 <= cfg_.command_timeout;

  if (plc_restarted_) {
    // A restarted PLC's axes are at rest and it refuses ENABLE until our frames echo its new
    // session (the power-up rule): the command rises again from zero by the resume ramp.
    output_ = {};
    was_running_ = false;
    plc_restarted_ = false;
  }

  std::uint32_t flags = 0;
  held_ = false;
  if (stop_requested_) {
    setState(BridgeState::kStopping,
             "stop requested: ramp, zero frames until at rest, then disable");
    if (plc_fault_) {  // the PLC has stopped its drives itself: nothing to ramp or to hold
      output_ = {};
      enabled_ = false;
    }
    flags = ramp(now_ns, dt, /*disable_at_zero=*/false) | link::kFlagStopping;
    if (plc_fault_ || feedback_fault_) flags |= link::kFlagFault;
    // At least stop_periods zero frames, so that one lost datagram cannot lose the disable;
    // held with ENABLE until at rest if the drives were enabled.
    if (link::fastest(output_) == 0.0 && holdDone(now_ns, cfg_.stop_periods, enabled_)) {
      enabled_ = false;  // the disable frame
      flags &= ~link::kFlagEnable;
      finished_ = true;
    }
  } else if (plc_fault_) {
    setState(BridgeState::kPlcFault,
             reset_sent_ || reset_request_ ? "reset sent: waiting for the PLC" : plc_fault_reason_);
    output_ = {};
    enabled_ = false;
    flags = link::kFlagFault;
    if (reset_request_) {
      flags |= link::kFlagReset;
      reset_request_ = false;
      reset_sent_ = true;
      reset_sequence_ = sequence_ + 1;  // this frame's
    }
  } else if (feedback_fault_) {
    setState(BridgeState::kFault, feedback_ok ? "feedback back: waiting for a reset command"
                                              : "feedback lost: ramp to zero, then disable");
    flags = ramp(now_ns, dt, /*disable_at_zero=*/true) | link::kFlagFault;
  } else if (!have_feedback_) {
    setState(BridgeState::kStarting, "waiting for the PLC's first feedback");
    output_ = {};
  } else if (!have_cmd_) {
    setState(BridgeState::kStarting, "waiting for the first command");
    output_ = {};
  } else if (!fresh) {
    setState(BridgeState::kStale, "command older than command_timeout: ramp to zero, hold enabled");
    ++counters_.stale_periods;
    flags = ramp(now_ns, dt, /*disable_at_zero=*/false);
  } else if (!last_cmd_.enable) {
    setState(BridgeState::kDisabled,
             "the command disables the drives: ramp to zero, then disable at rest");
    flags = ramp(now_ns, dt, /*disable_at_zero=*/true);
  } else {
    setState(BridgeState::kRunning, "following commands");
    follow(dt);
    enabled_ = true;
    flags = link::kFlagEnable;
  }
  was_running_ = state_ == BridgeState::kRunning;
  if (!held_) held_frames_ = 0;  // a later stop's hold starts afresh

  link::CommandFrame f;
  f.session = session_;
  f.sequence = ++sequence_;
  f.flags = flags;
  f.timestamp_ns = static_cast<std::uint64_t>(now_ns);
  f.timeout_us = static_cast<std::uint32_t>(std::llround(cfg_.plc_timeout * 1e6));
  f.echo_session = receiver_.peerSession();
  f.echo_sequence = receiver_.peerSequence();
  // Zero is +0.0, and a frame without ENABLE carries zero (docs: Common rules, flags).
  if (!(flags & link::kFlagEnable)) output_ = {};
  for (int i = 0; i < 3; ++i) f.velocity[i] = output_[i] == 0.0 ? 0.0 : output_[i];
  sent_ns_[f.sequence % kSentRing] = now_ns;
  ++counters_.frames_sent;
  return f;
}

void runBridgeLoop(BridgeMachine& machine, Clock& clock, Link& link, Mailboxes& mail,
                   const std::atomic<bool>& stop, std::int64_t period_ns) {
  TimingStats total, second;  // allocated here, before the loop
  std::uint8_t rx[512];
  std::uint8_t tx[link::kCommandSize];
  std::int64_t next = clock.now() + period_ns;
  std::int64_t second_start = next;
  BridgeState published_state = machine.state();
  bool published = false;  // the first status goes out in the first period
  while (!machine.finished()) {
    clock.sleepUntil(next);
    const std::int64_t now = clock.now();
    const double late_us = (now - next) * 1e-3;
    total.record(late_us);
    second.record(late_us);
    if (stop.load(std::memory_order_relaxed)) machine.requestStop();

    std::size_t n = 0;
    bool from_peer = false;
    std::int64_t arrival = now;
    // At most kMaxDatagramsPerPeriod a period, so that a flood cannot hold the loop; the rest
    // wait in the socket for the next period.
    int read = 0;
    for (; read < kMaxDatagramsPerPeriod && link.receive(rx, sizeof rx, &n, &from_peer, &arrival);
         ++read) {
      FeedbackSample fb;
      if (machine.onDatagram(std::min(arrival, now), rx, n, from_peer, &fb) &&
          !mail.feedback.push(fb)) {
        ++machine.counters().feedback_unpublished;
      }
    }
    if (read == kMaxDatagramsPerPeriod) ++machine.counters().receive_capped_periods;
    AxisCommand cmd;
    const bool fresh = mail.command.read(&cmd);
    link::encode(machine.tick(now, fresh ? &cmd : nullptr), tx);
    link.send(tx, sizeof tx);

    // Keep the grid: the next deadline is the next grid point after now; skipped ones are misses.
    next += period_ns;
    while (next <= now) {
      next += period_ns;
      ++machine.counters().deadline_misses;
    }
    // Once a second, and at once when the state changes (a fault is seen when it happens, not
    // up to a second later); the last second's window restarts on the second only.
    const bool second_over = now - second_start >= 1'000'000'000;
    if (!published || second_over || machine.finished() || machine.state() != published_state) {
      published = true;
      BridgeStatus s = machine.status(now);
      s.lateness_total = total.percentiles();
      s.lateness_second = second.percentiles();
      mail.status.write(s);
      published_state = s.state;
      if (second_over) {
        second.reset();
        second_start = now;
      }
    }
  }
}

}  // namespace odd::link
