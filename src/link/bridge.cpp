#include "offset_diff_drive/link/bridge.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace odd::bridge {

void Config::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0 && std::isfinite(v))) {
      throw std::invalid_argument(std::string("bridge: '") + name +
                                  "' must be finite and > 0, got " + std::to_string(v));
    }
  };
  if (!(period_ns > 0)) throw std::invalid_argument("bridge: 'period' must be > 0");
  positive(command_timeout, "command_timeout");
  positive(feedback_timeout, "feedback_timeout");
  positive(plc_timeout, "plc_timeout");
  positive(deceleration, "deceleration");
  for (double l : axis_limit) positive(l, "axis_limit");
  if (!(stop_periods >= 1)) throw std::invalid_argument("bridge: 'stop_periods' must be >= 1");
  if (!(plc_timeout * 1e9 >= period_ns)) {
    throw std::invalid_argument("bridge: 'plc_timeout' must be at least one period");
  }
}

const char* toString(State s) {
  switch (s) {
    case State::kStarting:
      return "starting";
    case State::kRunning:
      return "running";
    case State::kStale:
      return "stale";
    case State::kFault:
      return "fault";
    case State::kStopping:
      return "stopping";
  }
  return "unknown";
}

Core::Core(const Config& c) : cfg_(c) {
  cfg_.validate();
  sent_ns_.fill(-1);
}

void Core::setState(State s, const char* why) {
  state_ = s;
  reason_ = why;
}

bool Core::onDatagram(std::int64_t now_ns, const std::uint8_t* data, std::size_t n, bool from_peer,
                      FeedbackSample* out) {
  if (!from_peer) {
    ++counters_.foreign_frames;
    return false;
  }
  plc::FeedbackFrame f;
  const plc::DecodeError e = plc::decode(data, n, &f);
  if (e != plc::DecodeError::kOk) {
    ++counters_.feedback_invalid;
    ++counters_.invalid_by_reason[static_cast<int>(e)];
    return false;
  }
  std::uint32_t lost = 0;
  switch (feedback_seq_.check(f.sequence, &lost)) {
    case plc::SequenceTracker::Verdict::kDuplicate:
      ++counters_.feedback_duplicate;
      return false;
    case plc::SequenceTracker::Verdict::kOutOfOrder:
      ++counters_.feedback_out_of_order;
      return false;
    case plc::SequenceTracker::Verdict::kAccept:
      break;
  }
  counters_.feedback_lost += lost;
  ++counters_.feedback_received;
  last_feedback_ns_ = now_ns;
  out->received_ns = now_ns;
  out->frame = f;
  out->latency_ms = -1.0;
  // The echo tells which of our frames the PLC had last; its send time gives the latency.
  const std::int64_t sent = sent_ns_[f.echo_sequence % kSentRing];
  if (sent >= 0 && static_cast<std::uint32_t>(sequence_ - f.echo_sequence) < kSentRing) {
    out->latency_ms = (now_ns - sent) * 1e-6;
    if (now_ns - sent > cfg_.period_ns) ++counters_.feedback_late;
  }
  return true;
}

plc::CommandFrame Core::tick(std::int64_t now_ns, const AxisCommand* cmd) {
  if (first_tick_ns_ < 0) first_tick_ns_ = now_ns;
  const double dt = last_tick_ns_ < 0 ? 0.0 : (now_ns - last_tick_ns_) * 1e-9;
  last_tick_ns_ = now_ns;

  // Commands are checked here, where they take effect: never send what is rejected.
  if (cmd) {
    bool ok = true;
    for (int i = 0; i < 3; ++i)
      ok = ok && std::abs(cmd->rate[i]) <= cfg_.axis_limit[i];  // NaN fails
    if (ok) {
      last_cmd_ = *cmd;
      have_cmd_ = true;
    } else {
      ++counters_.rejected_commands;
    }
  }
  const bool fresh = have_cmd_ && (now_ns - last_cmd_.received_ns) * 1e-9 <= cfg_.command_timeout;
  const std::int64_t since_feedback =
      last_feedback_ns_ >= 0 ? now_ns - last_feedback_ns_ : now_ns - first_tick_ns_;
  const bool feedback_ok = since_feedback * 1e-9 <= cfg_.feedback_timeout;
  if (!feedback_ok) {
    fault_latched_ = true;
    if (last_feedback_ns_ >= 0) ++counters_.feedback_lost;
  } else if (fault_latched_ && cmd && cmd->reset) {
    fault_latched_ = false;
  }

  std::uint32_t flags = plc::kFlagEnable;
  std::array<double, 3> target{};
  if (stop_requested_) {
    if (stop_left_ < 0) stop_left_ = cfg_.stop_periods;
    setState(State::kStopping, "stop requested: zero frames, then disable");
    if (stop_left_ == 0) {
      flags = 0;  // the disable frame
      finished_ = true;
    } else {
      --stop_left_;
    }
    output_ = target;
  } else if (fault_latched_) {
    setState(State::kFault, feedback_ok ? "feedback back: waiting for a reset command"
                                        : "feedback lost: commanding zero");
    flags |= plc::kFlagFault;
    output_ = target;
  } else if (!have_cmd_) {
    setState(State::kStarting, "no command yet");
    flags = 0;
    output_ = target;
  } else if (!fresh) {
    setState(State::kStale, "command older than the timeout: ramping to zero");
    ++counters_.stale_periods;
    flags |= plc::kFlagStopping;
    const double step = cfg_.deceleration * dt;
    for (int i = 0; i < 3; ++i) {
      output_[i] =
          std::abs(output_[i]) <= step ? 0.0 : output_[i] - std::copysign(step, output_[i]);
    }
  } else {
    setState(State::kRunning,
             last_cmd_.enable ? "following commands" : "command disables the axes");
    output_ = last_cmd_.enable ? last_cmd_.rate : target;
    if (!last_cmd_.enable) flags = 0;
  }

  plc::CommandFrame f;
  f.sequence = ++sequence_;
  f.flags = flags;
  f.timestamp_ns = static_cast<std::uint64_t>(now_ns);
  f.timeout_us = static_cast<std::uint32_t>(cfg_.plc_timeout * 1e6);
  f.velocity = output_;
  sent_ns_[f.sequence % kSentRing] = now_ns;
  ++counters_.frames_sent;
  return f;
}

void runLoop(Core& core, Clock& clock, Link& link, Mailboxes& mail, const std::atomic<bool>& stop,
             std::int64_t period_ns) {
  TimingStats total, second;  // allocated here, before the loop
  std::uint8_t rx[512];
  std::uint8_t tx[plc::kCommandSize];
  std::int64_t next = clock.now() + period_ns;
  std::int64_t second_start = next;
  while (!core.finished()) {
    clock.sleepUntil(next);
    const std::int64_t now = clock.now();
    const double late_us = (now - next) * 1e-3;
    total.record(late_us);
    second.record(late_us);
    if (stop.load(std::memory_order_relaxed)) core.requestStop();

    bool from_peer = false;
    std::int64_t arrival = now;
    for (std::size_t n; (n = link.receive(rx, sizeof rx, &from_peer, &arrival)) > 0;) {
      FeedbackSample fb;
      if (core.onDatagram(std::min(arrival, now), rx, n, from_peer, &fb)) mail.feedback.write(fb);
    }
    AxisCommand cmd;
    const bool fresh = mail.command.read(&cmd);
    plc::encode(core.tick(now, fresh ? &cmd : nullptr), tx);
    link.send(tx, sizeof tx);

    // Keep the grid: the next deadline is the next grid point after now; skipped ones are misses.
    next += period_ns;
    while (next <= now) {
      next += period_ns;
      ++core.counters().deadline_misses;
    }
    if (now - second_start >= 1'000'000'000 || core.finished()) {
      Status s;
      s.time_ns = now;
      s.state = core.state();
      s.reason = core.reason();
      s.counters = core.counters();
      s.lateness_total = total.percentiles();
      s.lateness_second = second.percentiles();
      mail.status.write(s);
      second.reset();
      second_start = now;
    }
  }
}

}  // namespace odd::bridge
