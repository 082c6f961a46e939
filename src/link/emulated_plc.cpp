#include "offset_diff_drive/link/emulated_plc.h"

#include <algorithm>
#include <cstdio>

#include "offset_diff_drive/config/error.h"

namespace odd::link {
namespace {

bool inWindow(double t, double start, double length) {
  return start >= 0 && t >= start && (length < 0 || t < start + length);
}

}  // namespace

void EmulatorSettings::validate() const {
  if (!(deceleration > 0 && std::isfinite(deceleration))) {
    throw config::Error("plc_emulator: '--deceleration' must be finite and > 0, got " +
                        std::to_string(deceleration));
  }
  if (twice_every < 0) throw config::Error("plc_emulator: '--twice-every' must be >= 0");
  faults.validate("plc_emulator");
}

EmulatedPlc::EmulatedPlc(const EmulatorSettings& s, std::int64_t start_ns,
                         std::function<void(const std::string&)> notice)
    : s_((s.validate(), s)),
      notice_(std::move(notice)),
      plc_(std::make_unique<PlcSide>(randomSession(), s.deceleration)),
      link_(s.faults),
      start_ns_(start_ns),
      program_start_ns_(start_ns),
      last_update_ns_(start_ns) {}

void EmulatedPlc::tick(std::int64_t now_ns) {
  const double t = (now_ns - start_ns_) * 1e-9;
  if (restarts_ < s_.restart_after.size() && t >= s_.restart_after[restarts_]) {
    ++restarts_;
    const ReceiverCounters& k = plc_->counters();
    for (int i = 0; i < kReceiptCount; ++i) before_restart_.by_receipt[i] += k.by_receipt[i];
    before_restart_.sessions += k.sessions;
    before_restart_.sequence_gaps += k.sequence_gaps;
    plc_ = std::make_unique<PlcSide>(randomSession(), s_.deceleration);
    program_start_ns_ = now_ns;
    out_.clear();
    link_.clear();
    if (notice_) {
      char line[96];
      std::snprintf(line, sizeof line, "restarted at %.3f s, new session 0x%08x", t,
                    plc_->session());
      notice_(line);
    }
  }
  if (inWindow(t, s_.fault_after, -1)) {
    plc_->setFaultCause(inWindow(t, s_.fault_after, s_.fault_for) ? s_.fault_bits : 0u);
  }
}

void EmulatedPlc::advance(std::int64_t u) {
  if (u <= last_update_ns_) return;
  for (int i = 0; i < 3; ++i) position_[i] += velocity_[i] * (u - last_update_ns_) * 1e-9;
  last_update_ns_ = u;
  velocity_ = plc_->update(u);
}

void EmulatedPlc::queue(const std::vector<std::uint8_t>& bytes, std::int64_t due) {
  out_.push_back({due, bytes, false});
}

std::optional<CommandFrame> EmulatedPlc::onDatagram(std::int64_t arrival_ns, std::int64_t now_ns,
                                                    const std::uint8_t* data, std::size_t n) {
  arrival_ns = std::min(arrival_ns, now_ns);
  advance(arrival_ns);
  if (!plc_->onDatagram(arrival_ns, data, n)) return std::nullopt;  // counted by the receiver
  velocity_ = plc_->target();
  // Stamped with the time the encoders were integrated to (the frame's arrival), so that
  // positions and PLC clock agree.
  FeedbackFrame fb =
      plc_->reply(arrival_ns, static_cast<std::uint32_t>((now_ns - program_start_ns_) / 1'000'000));
  fb.position = position_;
  fb.velocity = velocity_;
  fb.torque = {};
  if (std::isfinite(s_.caster_angle)) {
    fb.flags |= kFeedbackCasterValid;
    fb.caster_angle = s_.caster_angle;
  } else {
    fb.caster_angle = std::nan("");  // no caster encoder
  }
  std::vector<std::uint8_t> b(kFeedbackSize);
  encode(fb, b.data());
  if (restarts_ == 0 && first_reply_.empty()) first_reply_ = b;
  std::vector<link::Outgoing> sent;
  const double t = (now_ns - start_ns_) * 1e-9;
  const bool out = link_.pass(t, now_ns, b.data(), b.size(), &sent);
  out_.insert(out_.end(), sent.begin(), sent.end());
  if (out && s_.twice_every > 0 && link_.replies() % static_cast<std::uint64_t>(s_.twice_every) == 0) {
    FeedbackFrame again = fb;
    again.sequence = plc_->reply(now_ns, fb.cycle).sequence;  // the PLC's next sequence
    std::vector<std::uint8_t> b2(kFeedbackSize);
    encode(again, b2.data());
    queue(b2, sent.front().due_ns);  // out: something was sent
  }
  return plc_->lastCommand();
}

std::vector<link::Outgoing> EmulatedPlc::due(std::int64_t now_ns) {
  advance(now_ns);
  const double t = (now_ns - start_ns_) * 1e-9;
  if (!stray_sent_ && s_.stray_after >= 0 && t >= s_.stray_after && !first_reply_.empty()) {
    stray_sent_ = true;
    queue(first_reply_, now_ns);
    if (notice_) {
      char line[96];
      std::snprintf(line, sizeof line, "sent a stray frame of the first session at %.3f s", t);
      notice_(line);
    }
  }
  std::vector<link::Outgoing> ready;
  while (!out_.empty() && out_.front().due_ns <= now_ns) {
    ready.push_back(std::move(out_.front()));
    out_.pop_front();
  }
  return ready;
}

std::string EmulatedPlc::summary() const {
  const ReceiverCounters& k = plc_->counters();
  char line[256];
  std::snprintf(
      line, sizeof line,
      "%lld commands accepted, %lld rejected, %llu replies, %lld bridge sessions, %lld sequence "
      "gaps, %lld timeouts; status 0x%x",
      static_cast<long long>(k.count(Receipt::kAccepted) + before_restart_.count(Receipt::kAccepted)),
      static_cast<long long>(k.rejected() + before_restart_.rejected()),
      static_cast<unsigned long long>(link_.replies()),
      static_cast<long long>(k.sessions + before_restart_.sessions),
      static_cast<long long>(k.sequence_gaps + before_restart_.sequence_gaps),
      static_cast<long long>(plc_->timeouts()), plc_->status());
  return line;
}

}  // namespace odd::link
